"""Numba building blocks every compiled function may use, and nothing above them.

The cache locator (:mod:`.numbacache`), literal-free constants (:mod:`.plain`), unmanaged
array views with plain loads and stores (:mod:`.nrt`), the kernels' own sin, cos, atan and
asin (:mod:`.kmath`) and the counter-based normal generator (:mod:`.rng`). Importing this
package is light: each module imports Numba itself.
"""
