//! Sparse volume data: brick grid, transforms, sources. (being written)
