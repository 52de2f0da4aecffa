//! recover (in progress)
