# State of one bidirectional brushed-motor electronic speed controller (paper Fig. 3),
# published continuously (>= 50 Hz).

uint8 FAULT_NONE=0
uint8 FAULT_NOT_ARMED=1      # safe start: waiting to see neutral input before arming
uint8 FAULT_FAILSAFE=2       # receiver failsafe: output forced to neutral
uint8 FAULT_POWER_OFF=3      # the wireless power switch is off
uint8 FAULT_UNDERVOLTAGE=4   # supply below the ESC's cut-off voltage

std_msgs/Header header

uint16 input_us          # [us] pulse width the ESC receives from the receiver
float32 duty             # [-1, 1] commanded duty cycle after deadband and slew limit
float32 voltage          # [V] signed voltage applied to the motor terminals (duty * supply)
float32 supply_voltage   # [V] battery voltage at the ESC input
bool armed               # true once the ESC has seen neutral input since power-up
uint8 fault              # one of FAULT_*
