//! GRSD descriptor (in progress).
