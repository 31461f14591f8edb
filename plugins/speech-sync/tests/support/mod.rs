//! Helpers shared by the tests.
#![allow(dead_code)]
