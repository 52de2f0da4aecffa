//! riemannian (in progress)
