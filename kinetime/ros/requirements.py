"""The optional ROS 2 libraries (``pip install 'kinetime[ros]'``), imported only by the runs
that read or write a bag, and a missing one named before any work starts."""

from __future__ import annotations

from functools import cache

from ..errors import ConfigError

#: The install that brings them.
FIX = "pip install 'kinetime[ros]' (or pip install rosbags)"


def require_rosbags(option: str) -> None:
    """Refuse ``option`` (a bag to read or write) when ``rosbags`` is not installed.

    Raises:
        ConfigError: naming the option and the install.
    """
    import importlib.util

    if importlib.util.find_spec("rosbags") is None:
        raise ConfigError(f"needs the rosbags library, which is not installed; {FIX}", option)


@cache
def ros_modules():
    """rosbags' ``Writer``, ``StoragePlugin`` and the ROS 2 Humble type store."""
    require_rosbags("--ros2")
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    return Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)
