//! # subdiv-iga — Loop-subdivision isogeometric analysis
//!
//! Will hold Loop subdivision (thesis (6.8)–(6.9)), exact evaluation of the limit surface and its
//! basis functions with derivatives (box splines on regular patches, Stam's method on irregular
//! ones), triangle Gauss quadrature, assembly of the mass, LBO and SLO stiffness matrices (6.7),
//! and a shift-invert generalised eigensolver with an inertia check (ch. 6.1, 5.1.1).
//!
//! Status: created by the foundation issue; the algorithms land with the subdivision issue.
