"""The build's steps after the pythonfmu FMUs, as modules build.py imports and calls in order.

ssp.py (build/KyivBench.ssp), native.py (build/native/: the C FMUs for every FMI 2.0
platform and their SSP), cross.py (the zig cross-compiler both use for non-Linux binaries), firmware.py
(build/firmware/: the logger sketch for the UNO, .elf and .hex, and the virtual UNO).
"""
