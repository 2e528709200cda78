//! # polycube — polycube structure and bijective parametric mapping
//!
//! Will hold charts, the chart adjacency graph and corners of a normal-space segmentation, the
//! validity constraints of thesis 4.1 and 5.2, the polycube structure (chart coordinates with
//! ordering constraints) and the bijective chart-to-polygon mapping of 4.1.2.
//!
//! Status: created by the foundation issue; the algorithms land with the polycube issue.
