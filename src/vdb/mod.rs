//! The OpenVDB reader. (being written)
