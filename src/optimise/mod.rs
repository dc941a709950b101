//! Optimisers behind one trait, stepped by one executor loop (DESIGN §9).
