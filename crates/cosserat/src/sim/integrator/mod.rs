//! Time integrators: how one (sub-)step advances the state from the forces. Today the explicit
//! scheme of the paper ([`explicit`]); implicit and static solvers go beside it.

pub(super) mod explicit;
