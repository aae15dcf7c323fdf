//! VFH descriptor (in progress).
