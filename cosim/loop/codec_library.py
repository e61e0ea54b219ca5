"""The frame codec's shared library (cosim/link_codec.c), built if needed: the link's one
door into the build system, entered on first use, never at import time."""


def link_codec():
    """Path of the compiled codec for the current source; compiles it the first time."""
    from ..fmubuild.builder import build_link_codec
    return build_link_codec()
