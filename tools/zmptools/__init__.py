"""zmp bus tools: libzmp through ctypes, the bus contract of dbc/zmp.dbc,
manoeuvre replay, the closed-loop plant, plots and log decoding."""
__version__ = "0.1.0"
