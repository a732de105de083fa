# Full state of the simulated robot, in the paper's generalized coordinates (Section 3.1,
# eta = (x, y, z, phi, theta, psi, alpha_s, alpha_r)). World frame: ENU (REP-103), which is
# the paper's U-XYZ frame. SI units, angles in radians.

uint8 MEDIUM_LAND=0
uint8 MEDIUM_WATER=1
uint8 MEDIUM_SHORE=2

std_msgs/Header header

# Generalized coordinates.
float64 x          # [m] shell centre, east
float64 y          # [m] shell centre, north
float64 z          # [m] heave of the shell centre from its rest height
float64 phi        # [rad] IDU roll (lean about its forward axis)
float64 theta      # [rad] IDU pitch about the main axis (pendulum swing)
float64 psi        # [rad] IDU yaw (ENU heading of the rolling direction)
float64 alpha_s    # [rad] shell angle relative to the IDU about the main axis
float64 alpha_r    # [rad] rotator angle relative to the IDU about its spin axis

# Generalized velocities.
float64 x_dot        # [m/s]
float64 y_dot        # [m/s]
float64 z_dot        # [m/s]
float64 phi_dot      # [rad/s]
float64 theta_dot    # [rad/s]
float64 psi_dot      # [rad/s]
float64 alpha_s_dot  # [rad/s]
float64 alpha_r_dot  # [rad/s]

float64 speed            # [m/s] signed forward speed along the heading psi
uint8 medium             # MEDIUM_*
float64 immersion_depth  # [m] depth of the shell's lowest point below the water surface (0 on land)

float64 roll_motor_current  # [A]
float64 spin_motor_current  # [A]
float64 roll_torque         # [N m] rolling-motor torque on the shell (tau_l)
float64 spin_torque         # [N m] spinning-motor torque on the rotator (tau_r)
float64 battery_voltage     # [V]
float64 camera_pan          # [rad] camera pan servo angle
bool fins_touch_ground      # a fin would touch flat ground (lean above the fin-contact threshold)
