//! What a person reads: the `analyze` text and JSON ([`report`]), the `outline` listing and
//! `analyze`'s object block ([`outline_report`]), the summary of a finished sweep
//! ([`sweep_report`]), and the pictures ([`draw`]). Nothing here
//! computes the model; it formats what the layers above computed.

pub mod draw;
pub mod outline_report;
pub mod report;
pub mod sweep_report;
