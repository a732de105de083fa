# The ampsphere node graph, started by `ampsphere up` (one process per node; with
# `--one-process` all of them in one, on one executor: package nodes only).
# Every node's topics are relative, so they live under the robot namespace.
namespace: /ampsphere
nodes:
  dynamics:                      # physics: ESC voltages in, state out; owns /clock in fast mode
    package: ampsphere_sim
    executable: dynamics
    parameters: [ampsphere_sim/config/dynamics.yaml]
  receiver:                      # RF receiver + two ESCs + camera servo
    package: ampsphere_control
    executable: receiver
    parameters: [ampsphere_control/config/receiver.yaml, ampsphere_control/config/esc.yaml]
  roll_pid:                      # speed loop -> CH1 override in AUTO
    package: ampsphere_control
    executable: roll_pid
    parameters: [ampsphere_control/config/roll_pid.yaml]
  spin_pid:                      # heading loop -> CH2 override in AUTO
    package: ampsphere_control
    executable: spin_pid
    parameters: [ampsphere_control/config/spin_pid.yaml]
  camera:                        # onboard camera: renders the world, JPEG (up --no-camera: off)
    package: ampsphere_view
    executable: camera
    parameters: [ampsphere_view/config/camera.yaml]
  view:                          # Foxglove view (ampsphere up --view): scene, relay, teleop
    package: ampsphere_view
    executable: view
    parameters: [ampsphere_view/config/view.yaml]
    enabled: false
