"""Headless ParaView: keeps a connection to the virtual X server open while pvpython renders.

Imported by the pvpython scripts (render_collapse.py, render_3d.py) before paraview itself.
"""
import ctypes
import ctypes.util
import os
import time


def hold_x_display():
    """Keeps one connection to the X server open for the whole run. An X server resets when its
    last client leaves, and refuses connections meanwhile; ParaView opens and closes a display
    connection while probing OpenGL and then opens the one it renders with, which under a fresh
    Xvfb (xvfb-run without -noreset) then fails now and then ("bad X server connection")."""
    if not os.environ.get("DISPLAY"):
        return None
    try:
        x11 = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
    except OSError:
        return None
    x11.XOpenDisplay.restype = ctypes.c_void_p
    for _ in range(50):
        display = x11.XOpenDisplay(None)
        if display:
            return display
        time.sleep(0.1)
    return None
