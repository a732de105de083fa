# Default parameters of the ampsphere model: output of `python -m ampsphere_sim.calibrate --write --hold c_d_scale=0.7117390654154923`.
# Fitted: roll_k_t, c_traction, fin_height; held: c_d_scale; objective 1.83644.
model:
  radius: 0.175  # [m] shell radius R (diameter 350 mm)
  m_s: 1.6  # [kg] shell with its fins
  m_p: 2.0  # [kg] IDU platform (bar of length 2R on the main axis)
  m_r: 2.2  # [kg] rotator (ballast)
  l_oa: 0.08  # [m] main axis to rotator centre of mass, l_OA
  i_s: 0.0308  # [kg m^2] shell inertia I_sYY (= I_sXX = I_sZZ, eq. 32)
  i_p_yy: 0.00053  # [kg m^2] platform inertia about the main axis I_pYY
  i_r_yy: 0.0045  # [kg m^2] rotator inertia I_rYY (= I_rXX, hollow cube)
  zeta: 0.02  # [N m s] viscous damping between shell and IDU (eq. 41)
  zeta_r: 0.001  # [N m s] viscous damping of the rotator bearing
  g: 9.81  # [m/s^2] gravitational acceleration
  rho_w: 1000.0  # [kg/m^3] water density
  nu: 1.139e-06  # [m^2/s] kinematic viscosity of water at 15 C
  added_mass_h: 0.5  # [-] horizontal added mass / displaced mass at rest
  added_mass_v: 0.5  # [-] vertical (heave) added mass / displaced mass
  heave_damping: 35.0  # [N s/m] linear heave (wave radiation) damping
  yaw_damping_water: 0.005  # [N m s] linear skin yaw damping of the shell
  friction_model: 'slip'  # [-] 'slip': eq. 26 from the shell's slip speed; 'paper': constant R_f
  r_f_scale: 1.0  # [-] factor on the frictional resistance of eq. 21-26 only
  r_f_paper: 0.04  # [N] paper's constant R_f (V_equ = 0.4 m/s)
  v_eps: 0.01  # [m/s] regularising slip speed of the 'paper' friction
  c_traction: 0.31880625826739284  # [-] shell-traction coefficient beyond eq. 26 (calibrated)
  c_d_scale: 0.7117390654154923  # [-] factor on the Morsi-Alexander sphere C_D (calibrated)
  n_fins: 16  # [-] total fin count, even, split equally between hemispheres
  fin_shape: 'triangle'  # [-] 'triangle' (apex out) or 'rectangle'
  fin_height: 0.02000000025427547  # [m] radial height of a fin above the shell
  fin_base: 0.08  # [m] fin base length along the meridian
  fin_polar_angle: 0.6981317007977318  # [rad] polar angle of the fin centre from the main axis
  fin_stagger: 0.39269908169872414  # [rad] azimuth offset of the second hemisphere fins
  fin_levels: 2  # [-] radial strips per fin (each with its own velocity)
  c_lmax: 0.92  # [-] fin maximum lift coefficient C_Lmax (eq. 27)
  c_dmax: 1.12  # [-] fin maximum drag coefficient C_Dmax (eq. 28)
  mu_ground: 0.8  # [-] unused by the model: the world file sets the friction
  c_rr: 0.03  # [-] rolling-resistance coefficient (lever c_rr * R)
  pivot_radius: 0.001  # [m] effective pivot-friction radius r_p (torque mu N r_p)
  v_creep: 0.05  # [m/s] unused: the fins stick (their bristle); kept for old files
  omega_creep: 0.05  # [rad/s] creep rate regularising rolling resistance
  pivot_creep: 0.005  # [rad/s] creep yaw rate regularising pivot friction (static-like below it)
  contact_stiffness: 100000.0  # [N/m] penalty stiffness of a shell or fin contact (sinkage N/k); > 0, RK4 at 1 ms stable to about 3e6
  contact_damping: 1000.0  # [N s/m] penalty damping of a contact (0.66 of critical for 5.8 kg); >= 0
  stick_stiffness: 100000.0  # [N/m] tangential stiffness of the shell-ground stiction bristle (pre-slip deflection mu N / k); > 0
  stick_damping: 300.0  # [N s/m] damping of the stiction bristle (Kelvin-Voigt; relaxation rate k / c in slip); > 0
  roll_k_t: 0.021783658349577753  # [N m/A] roll motor torque / back-EMF constant (motor side)
  roll_gear: 300.0  # [-] roll reduction ratio, motor to main axis
  roll_r_w: 8.0  # [ohm] roll motor winding resistance
  roll_i_max: 0.46  # [A] roll ESC current limit (sets the torque limit)
  roll_eff: 0.49  # [-] roll gear train efficiency
  roll_j_m: 3e-06  # [kg m^2] roll motor rotor inertia (motor side; J_m N^2 on alpha_s); >= 0
  roll_i_0: 0.1  # [A] roll motor no-load current at 24 V (speed-proportional loss); >= 0
  spin_k_t: 0.02  # [N m/A] spin motor torque / back-EMF constant (motor side)
  spin_gear: 20.0  # [-] spin gearbox ratio
  spin_r_w: 6.0  # [ohm] spin motor winding resistance
  spin_i_max: 1.5  # [A] spin ESC current limit
  spin_eff: 0.8  # [-] spin gearbox efficiency
  spin_j_m: 3e-06  # [kg m^2] spin motor rotor inertia (motor side; J_m N^2 on alpha_r); >= 0
  spin_i_0: 0.1  # [A] spin motor no-load current at 24 V (speed-proportional loss); >= 0
  battery_v_full: 25.2  # [V] open-circuit voltage when full (6 x 4.20 V)
  battery_v_empty: 21.0  # [V] open-circuit voltage when empty (6 x 3.50 V)
  battery_capacity: 0.45  # [A h] usable capacity (full to empty)
  battery_r_int: 0.15  # [ohm] internal resistance of the pack and its wiring
  base_current: 0.35  # [A] receiver, camera, video link and BEC draw
  servo_slew: 5.236  # [rad/s] servo slew rate (60 deg in 0.2 s)
  servo_limit: 1.5708  # [rad] servo travel each side of centre
  servo_current: 0.1  # [A] servo current while moving
