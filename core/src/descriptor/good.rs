//! GOOD descriptor (in progress).
