//! # mecanum-plot
//!
//! Figures (PNG and SVG) built from [`mecanum_sim::SimulationResponse`]s and
//! nothing else: the paper's Figs. 2-6 and an observer figure.
#![deny(missing_docs)]

pub mod figures;
pub mod panel;

pub use figures::{FigureSet, paper_figures};
pub use panel::{Panel, PlotError, Series};
