"""The cores wired as the nodes will wire them: transmitter -> receiver -> ESC, and AUTO."""

import math

from ampsphere_control.channels import CH_MODE, CH_ROLL, Mode, OVERRIDE_NO_CHANGE
from ampsphere_control.loops import SpeedLoop
from ampsphere_control.rc.esc import Esc, EscFault
from ampsphere_control.rc.receiver import Receiver
from ampsphere_control.teleop.transmitter import Transmitter
import pytest

DT = 0.01  # [s] simulation tick; frames are sent whenever due (70 Hz)


class Chain:
    def __init__(self):
        self.tx, self.rx, self.esc = Transmitter(), Receiver(), Esc()
        self.t = 0.0
        self.link = True
        self.last_frame = None

    def tick(self):
        self.t = round(self.t + DT, 9)
        if self.link and self.tx.due(self.t):
            f = self.tx.frame(self.t)
            self.rx.receive_frame(self.t, f.transmitter_id, f.sequence, f.channels_us)
            self.last_frame = self.t
        status = self.rx.status(self.t)
        out = self.esc.step(status.outputs_us[CH_ROLL], 24.0, DT, failsafe=status.failsafe)
        return status, out

    def run(self, seconds):
        for _ in range(int(round(seconds / DT))):
            result = self.tick()
        return result


def test_full_forward_then_link_loss_drops_esc_to_neutral_at_once():
    """If the pilot holds full forward and the link dies, then expect 0 V at once at failsafe.

    The ESC keeps 24 V until the failsafe timeout and drops to 0 V in the very tick failsafe
    starts (no slew).
    """
    chain = Chain()
    chain.run(0.2)  # arms on the neutral failsafe output, then on the pilot's neutral
    chain.tx.set_stick(CH_ROLL, 1.0)
    status, out = chain.run(1.0)
    assert out.voltage == pytest.approx(24.0) and out.fault is EscFault.NONE
    chain.link = False
    last_frame = chain.last_frame
    while True:
        status, out = chain.tick()
        if status.failsafe:
            break
        assert out.voltage == pytest.approx(24.0)
    assert chain.t - last_frame == pytest.approx(1.0, abs=DT)
    assert out.duty == 0.0 and out.fault is EscFault.FAILSAFE
    assert status.failsafe_events == 1


def test_auto_speed_loop_through_receiver_override():
    """If AUTO engages and the speed loop overrides CH1, then expect 0.3 m/s on water.

    After 25 s the speed is within 3 % of 0.3 m/s while the pilot's stick stays neutral.
    """
    chain = Chain()
    loop = SpeedLoop.from_params({})
    chain.run(0.2)
    chain.tx.set_mode(Mode.AUTO)
    status, _ = chain.run(0.2)
    assert status.auto_engaged and status.mode is Mode.AUTO
    speed, alpha = 0.0, math.exp(-DT / 1.7)
    for k in range(int(25.0 / DT)):
        status, out = chain.tick()
        if k % 5 == 0:  # the loop node runs at 20 Hz
            result = loop.step(5 * DT, engaged=status.auto_engaged and not status.failsafe,
                               speed=speed, current_output_us=status.outputs_us[CH_ROLL],
                               speed_setpoint=0.3)
            chain.rx.receive_override(chain.t, [result.override_us] + [OVERRIDE_NO_CHANGE] * 8)
        speed = alpha * speed + (1.0 - alpha) * 0.4 * out.duty
    assert status.override_active and status.inputs_us[CH_ROLL] == 1500
    assert speed == pytest.approx(0.3, rel=0.03)
    chain.tx.set_pulse(CH_MODE, 1000)
    status, _ = chain.run(0.1)
    assert not status.auto_engaged and status.outputs_us[CH_ROLL] == 1500
