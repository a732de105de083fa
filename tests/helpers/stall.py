"""Tell a late failsafe that measures the receiver's timing from one that measures a stall.

The receiver enters failsafe at its first ESC update after ``failsafe_timeout`` without an
accepted frame. A receiver descheduled across that moment (a loaded machine) publishes the
update late, for that reason alone: a gap of ESC_STALL_S or more between the failsafe's own
ESC state and the one before it says so. Tests repeat such an attempt instead of reading its
lateness as the failsafe's; a late failsafe without that gap stays a failure.
"""

ESC_STALL_S = 0.06  # [s] two missed updates of the receiver's 50 Hz ESC timer


def silent_before(stamps, t_first):
    """Return how long [s] no ESC state came before the one stamped ``t_first`` (0: none)."""
    before = [t for t in stamps if t < t_first]
    return t_first - max(before) if before else 0.0


def late_after_stall(stamps, t_last_frame, t_first, timeout, slack=0.1):
    """Tell whether a failsafe is late only because the receiver stalled right before it.

    Late: its ESC state at ``t_first`` [s] comes more than ``timeout`` + ``slack`` after the
    last frame; ``stamps``: the stamps [s] of that ESC's states since the last frame.
    """
    return (t_first - t_last_frame > timeout + slack
            and silent_before(stamps, t_first) >= ESC_STALL_S)
