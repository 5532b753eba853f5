"""Spatial reordering on the device: per-particle arrays gathered through a permutation.

A permutation ``perm`` of length N says which old index moves to each new place: new[s] =
old[perm[s]]. Contact tables are gathered by ``kernels.contacts.gather_rows`` (the layout's home).
"""

from typing import Any

import warp as wp


@wp.kernel
def gather(src: wp.array(dtype=Any), perm: wp.array(dtype=wp.int32), dst: wp.array(dtype=Any)):
    """dst[s] = src[perm[s]]."""
    s = wp.tid()
    dst[s] = src[perm[s]]


@wp.kernel
def gather_blocks(src: wp.array(dtype=Any), perm: wp.array(dtype=wp.int32), width: wp.int32,
                  dst: wp.array(dtype=Any)):
    """Blocks of ``width`` values per particle (row-major (N, width)): dst block s = src block perm[s]."""
    s, c = wp.tid()
    dst[s * width + c] = src[perm[s] * width + c]


@wp.kernel
def invert(perm: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32)):
    """inverse[perm[s]] = s: the new place of each old index."""
    s = wp.tid()
    inverse[perm[s]] = s
