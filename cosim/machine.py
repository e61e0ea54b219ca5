"""This machine's capacity, as the build and the campaign engine size their pools by it."""
import os


def cores():
    """The cores this process may run on (the affinity mask where the OS has one)."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
