//! polish (in progress)
