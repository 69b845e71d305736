"""The exceptions of glory. Every message is one line, the same as the ``glory`` command line's
(without its ``glory:`` prefix), naming the keyword argument where the CLI names its flag."""


class GloryError(Exception):
    """Base class of every error glory raises on its own."""


class InvalidInputError(GloryError, ValueError):
    """An argument is outside what glory accepts (the message names it and the allowed range)."""


class TableFileError(GloryError, ValueError):
    """A ``.glorylut`` file is not a valid table (checksum, structure or id)."""


class ServerError(GloryError):
    """A glory server could not be reached, stayed busy, refused the request or failed it."""


__all__ = ["GloryError", "InvalidInputError", "TableFileError", "ServerError"]
