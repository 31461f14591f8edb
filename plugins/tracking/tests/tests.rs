//! fap-tracking's integration tests, one module per area.

mod arkit;
