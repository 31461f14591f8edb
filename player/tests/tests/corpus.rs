//! CANDIDE-3 played with the corpus .fap files: written once `fat::import`
//! and the `fap-codec` reader are on main.
