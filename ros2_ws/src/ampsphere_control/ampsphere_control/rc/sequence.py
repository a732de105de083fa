"""Serial-number arithmetic for the 32-bit frame sequence (RFC 1982, SERIAL_BITS = 32)."""

from ampsphere_control.channels import SEQUENCE_MODULUS

HALF_MODULUS = SEQUENCE_MODULUS // 2


def next_sequence(sequence: int) -> int:
    """
    Return the sequence number after ``sequence``, wrapping from 2^32 - 1 to 0.

    >>> next_sequence(41), next_sequence(2 ** 32 - 1)
    (42, 0)
    """
    return (sequence + 1) % SEQUENCE_MODULUS


def sequence_newer(candidate: int, reference: int) -> bool:
    """
    Return True if ``candidate`` is greater than ``reference`` in RFC 1982 serial arithmetic.

    ``candidate`` is newer when it lies 1 to 2^31 - 1 steps after ``reference`` modulo 2^32.
    Equal numbers are not newer; a distance of exactly 2^31 is undefined in RFC 1982 and
    treated as not newer.

    >>> sequence_newer(6, 5), sequence_newer(5, 5), sequence_newer(4, 5)
    (True, False, False)
    >>> sequence_newer(0, 2 ** 32 - 1), sequence_newer(2 ** 32 - 1, 0)
    (True, False)
    >>> sequence_newer(2 ** 31, 0)
    False
    """
    distance = (candidate - reference) % SEQUENCE_MODULUS
    return 0 < distance < HALF_MODULUS
