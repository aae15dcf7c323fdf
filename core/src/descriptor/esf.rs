//! ESF descriptor (in progress).
