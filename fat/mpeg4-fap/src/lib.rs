//! The vocabulary of MPEG-4 facial animation (ISO/IEC 14496-2 FBA), with no
//! dependencies: the 68 Facial Animation Parameters and their units
//! ([`fap`]), the 84 feature points ([`feature_points`]), the 14 visemes
//! ([`viseme`]), the 6 expressions ([`expression`]) and one frame of FAPs
//! ([`FapFrame`], [`frame`]).
//!
//! Everything that speaks FAPs stands on this crate: the face model (`fat`),
//! the `FapSource` trait, the plugin SDK and host, the codecs and every
//! content source. It has no parser, no geometry and no I/O, so a plugin that
//! only produces frames compiles this and little else. The optional `serde`
//! feature derives serde's traits for the frame types.
//!
//! ```
//! use mpeg4_fap::fap::{self, FapuKind};
//! use mpeg4_fap::FapFrame;
//!
//! let open_jaw = fap::by_name("open_jaw").unwrap();
//! assert_eq!((open_jaw.number, open_jaw.unit), (3, Some(FapuKind::MNS)));
//! assert_eq!(open_jaw.feature_points[0].to_string(), "2.1");
//!
//! let mut frame = FapFrame::default();
//! frame.set(3, 512.0).unwrap();
//! assert!(frame.validate().is_ok());
//! frame.set(3, 7441.0).unwrap(); // beyond 1860 steps of open_jaw's QP 4
//! assert!(frame.validate().is_err());
//! assert!(frame.set(70, 1.0).is_err()); // there is no FAP 70
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod expression;
pub mod fap;
pub mod feature_points;
pub mod frame;
pub mod quote;
pub mod viseme;

pub use fap::{FapInfo, FapuKind};
pub use feature_points::FeaturePoint;
pub use frame::{
    Expression, FAP_COUNT, FapFrame, FapMask, FapNumberError, FrameError, RangeCheck, Viseme,
};
