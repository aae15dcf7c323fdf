//! Geometry of an object view: points and clouds, the local reference frame and its 3×3
//! eigen-solver, spatial indexes (a uniform grid and PCL's FLANN kd-tree), surface normals
//! and the orthographic views the CNN sees (paper §3.1).

pub mod cloud;
pub mod eigen;
pub mod flann_kdtree;
pub mod frame;
pub mod normals;
pub mod spatial;
pub mod views;
