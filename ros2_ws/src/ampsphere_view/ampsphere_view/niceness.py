"""Lower the scheduling priority of the whole process, every thread of it (pure: no rclpy).

On Linux a niceness belongs to a thread: ``os.nice`` changes the calling thread's only, and
threads created before keep theirs. A node's middleware threads (Fast DDS's receive and event
threads, made when the node's participant is made, before its parameters can be read) are
the ones that take every message in, so :func:`nice_process` sets every thread of
``/proc/self/task``; threads made later inherit from their creator.
"""

import os


def nice_process(increment):
    """Add ``increment`` (0-19) to the niceness of every thread; return how many were set."""
    increment = int(increment)
    if not 0 <= increment <= 19:
        raise ValueError(f'niceness increment must lie in 0-19, got {increment}')
    if increment == 0:
        return 0
    try:
        tids = [int(t) for t in os.listdir('/proc/self/task')]
    except OSError:  # no /proc: the calling thread only
        os.nice(increment)
        return 1
    done = 0
    for tid in tids:
        try:
            now = os.getpriority(os.PRIO_PROCESS, tid)
            os.setpriority(os.PRIO_PROCESS, tid, min(19, now + increment))
            done += 1
        except OSError:  # the thread has ended meanwhile
            continue
    return done
