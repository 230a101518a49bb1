"""aheadcover: plan where a UAV must fly so the terrain ahead of a moving ground vehicle is seen in time."""

__version__ = "0.1.0"
