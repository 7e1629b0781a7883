"""Compiler flags shared by every Numba kernel.

``fastmath=True`` would also assume that no NaN or Inf ever occurs, which would
let LLVM delete the checks that detect an unstable voice. Only the flags that
keep NaN/Inf semantics are enabled.
"""

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
