"""The compiled C of a build, called from Python through one ctypes layer."""
