"""The one exception type of the bag tools, with one-line messages for the command line."""


class BagError(Exception):
    """A bag, file or argument the tools cannot work with; ``str(err)`` is one line."""

    def __init__(self, message: str):
        super().__init__(' '.join(str(message).split()))


class MessageDefinitionNotFound(BagError):
    """No ``.msg`` file for a message type under any of the searched prefixes."""
