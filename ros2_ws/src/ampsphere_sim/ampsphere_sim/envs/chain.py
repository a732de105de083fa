"""The pilot's electronics in the loop of the headless model, at the graph's rates (pure).

:class:`ElectronicsChain` wires the pure cores the node graph runs, in the order the nodes
see them, around one :class:`~ampsphere_sim.model.simulator.Simulator`::

    Transmitter (sticks in -1..1 -> pulses 1500 + 500 stick [us], frames at 70 Hz)
      -> Receiver (bound id, frame checks, failsafe, calibration, control range)
      -> Esc x 2 (deadband, slew limit, safe start; supply = the battery's present voltage)
         and the camera PanServo (CH3), all stepped every 1 / esc_rate_hz (50 Hz: 20 ms)
      -> Simulator roll / spin voltages and camera pan -> Simulator.step (RK4, <= 1 ms)

exactly as the teleop, receiver and dynamics nodes chain them
(``ampsphere_control.receiver_node``, ``ampsphere_bringup.closed_loop``): frames are received
at their own times ``k / frame_rate_hz``, the receiver is given the robot's position and
battery voltage at each ESC update (range check, ESC supply), and the voltages the ESCs put
out hold until the next update. What the graph adds and this leaves out is its middleware
delay (in fast lockstep an ESC update reaches the physics one 10 ms tick later, a frame
within one tick): the chain here is the ideal one, deterministic, at the graph's rates.
"""

import math
from typing import Mapping, Optional

from ampsphere_control.channels import CH_PAN, CH_ROLL, CH_SPIN
from ampsphere_control.rc.esc import Esc, EscConfig
from ampsphere_control.rc.receiver import Receiver, ReceiverConfig
from ampsphere_control.rc.servo import PanServo, ServoConfig
from ampsphere_control.teleop.transmitter import Transmitter, TransmitterConfig

ESC_RATE_HZ = 50.0  # [Hz] the receiver node's esc_rate_hz default (a servo pulse every 20 ms)
_EPS = 1e-9  # [s] tolerance of event times on their grids


class ElectronicsChain:
    """Transmitter -> receiver -> ESCs and servo -> simulator, advanced in simulated time.

    ``sim`` is reset by the caller (its time restarts at 0); then :meth:`reset` starts the
    electronics afresh at ``sim.t``. ``receiver_params``, ``esc_params``, ``servo_params``
    and ``transmitter_params`` are the nodes' parameters (ROS names, validated by the cores'
    ParamSpecs; missing names take the shipped defaults).
    """

    def __init__(self, sim, receiver_params: Optional[Mapping[str, object]] = None,
                 esc_params: Optional[Mapping[str, object]] = None,
                 servo_params: Optional[Mapping[str, object]] = None,
                 transmitter_params: Optional[Mapping[str, object]] = None,
                 esc_rate_hz: float = ESC_RATE_HZ):
        if not (math.isfinite(esc_rate_hz) and 10.0 <= esc_rate_hz <= 500.0):
            raise ValueError(f'esc_rate_hz must lie in [10, 500] Hz, got {esc_rate_hz!r}')
        self.sim = sim
        self.receiver_config = ReceiverConfig.from_params(receiver_params or {})
        self.esc_config = EscConfig.from_params(esc_params or {})
        self.servo_config = ServoConfig.from_params(servo_params or {})
        self.transmitter_config = TransmitterConfig.from_params(transmitter_params or {})
        self.esc_period = 1.0 / float(esc_rate_hz)  # [s]
        self.reset()

    def reset(self) -> None:
        """Power up at ``sim.t``: sticks centred, MANUAL, ESCs armed on the first neutral."""
        self.tx = Transmitter(self.transmitter_config)
        self.rx = Receiver(self.receiver_config)
        self.escs = {CH_ROLL: Esc(self.esc_config), CH_SPIN: Esc(self.esc_config)}
        self.servo = PanServo(self.servo_config)
        self.t0 = float(self.sim.t)
        self._frames_sent = 0  # frame k goes out at t0 + k * tx.period
        self._updates = 0  # ESC update k happens at t0 + k * esc_period
        self.status = None  # the receiver's status at the last ESC update
        self.voltages = {CH_ROLL: 0.0, CH_SPIN: 0.0}  # [V] what the ESCs put out now
        self.out = self.sim.output()
        self._update(self.t0, first=True)

    @property
    def sticks(self) -> tuple:
        """(roll, spin, pan) stick positions the transmitter sends now, each in [-1, 1]."""
        return (self.tx.stick(CH_ROLL), self.tx.stick(CH_SPIN), self.tx.stick(CH_PAN))

    def set_sticks(self, roll: float, spin: float, pan: float = 0.0) -> None:
        """Move the sticks: ``roll`` (CH1), ``spin`` (CH2), ``pan`` (CH3) in [-1, 1] (clamped).

        A pulse is a whole microsecond (``1500 + 500 stick``, rounded), as on the radio.
        """
        self.tx.set_stick(CH_ROLL, roll)
        self.tx.set_stick(CH_SPIN, spin)
        self.tx.set_stick(CH_PAN, pan)

    def advance(self, duration: float):
        """Run the chain and the physics for ``duration`` [s]; return the last Output."""
        if not (math.isfinite(duration) and duration >= 0.0):
            raise ValueError(f'duration must be a finite time >= 0 s, got {duration!r}')
        end = self.sim.t + duration
        while True:
            t_update = self.t0 + self._updates * self.esc_period
            if t_update > end + _EPS:
                break
            if t_update > self.sim.t + _EPS:
                self.out = self.sim.step(t_update - self.sim.t)
            self._update(t_update)
        if end > self.sim.t + _EPS:
            self.out = self.sim.step(end - self.sim.t)
        return self.out

    def _send_frames(self, until: float) -> None:
        """Send every frame due by ``until`` [s] at its own time (70 Hz), in order."""
        period = self.tx.period
        while self.t0 + self._frames_sent * period <= until + _EPS:
            t = self.t0 + self._frames_sent * period
            frame = self.tx.frame(t)
            self.rx.receive_frame(t, frame.transmitter_id, frame.sequence, frame.channels_us)
            self._frames_sent += 1

    def _update(self, t: float, first: bool = False) -> None:
        """Do the receiver node's ESC update at ``t`` [s]: state in, frames, ESCs and servo."""
        v = self.out.values
        supply = v['battery_voltage']
        self.rx.receive_state(v['x'], v['y'], supply)  # range check; the ESCs' supply
        self._send_frames(t)
        status = self.rx.status(t)
        self.status = status
        dt = 1e-9 if first else self.esc_period  # the node's first update has no interval
        for channel, esc in self.escs.items():
            out = esc.step(status.outputs_us[channel], max(0.0, supply), dt,
                           failsafe=status.failsafe)
            self.voltages[channel] = out.voltage
        self.sim.set_roll_voltage(self.voltages[CH_ROLL])
        self.sim.set_spin_voltage(self.voltages[CH_SPIN])
        self.sim.set_camera_pan(self.servo.step(status.outputs_us[CH_PAN], dt))
        self._updates += 1
