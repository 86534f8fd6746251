"""The compiled machinery: the engine's interface, loop body, lane pass and kernel modules.

The engine's declared interface (:mod:`.interface`), its loop body (:mod:`.engine`), the
lane pass (:mod:`.lanepass`), law calls by address (:mod:`.lawcall`), and the generated
kernel modules (:mod:`.kernels`) named by a content hash of their import closure
(:mod:`.cachekey`). Nothing here is public API; :mod:`quadbench.sim` builds runs and calls
into it.
"""
