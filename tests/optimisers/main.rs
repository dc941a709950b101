//! Optimisers on problems with known minima (docs/design.md#9-optimisers), one module per problem
//! class: smooth (Rosenbrock), bounded (active bounds, least squares), the paper's criteria of a
//! linear signal, and the bookkeeping every run shares (budgets, observers, settings).

mod bookkeeping;
mod bounded;
mod criteria;
mod problems;
mod smooth;
