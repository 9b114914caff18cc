//! # mecanum-plot
//!
//! Figures (PNG and SVG) built from [`mecanum_sim::SimulationResponse`]s and
//! nothing else: the paper's Figs. 2-6, an observer figure, the figures of a
//! comparison of controllers, and the figures of a Monte Carlo sweep.
#![deny(missing_docs)]

pub mod animation;
pub mod compare_figures;
pub mod figures;
pub mod identify_figures;
pub mod names;
pub mod noise_figures;
pub mod panel;
pub mod replay_figures;
pub mod sweep_figures;
pub mod tune_figures;

pub use compare_figures::compare_figures;
pub use figures::{FigureSet, paper_figures, run_figures};
pub use noise_figures::noise_figure;
pub use panel::{Panel, PlotError, Series};
pub use replay_figures::model_error_figure;
pub use sweep_figures::sweep_figures;
pub use tune_figures::tune_figure;
