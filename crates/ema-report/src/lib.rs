//! The report of the `ema` toolkit: Table 1 and Table 2 as CSV, Markdown
//! and terminal text ([`report`]), the figures after the paper's Figures
//! 5-13 as SVG ([`figures`]), the map of a design family
//! ([`design_map`]), what the report shows of a configuration
//! ([`info`]), `ema reproduce` end to end with its output directory
//! ([`reproduce`]), and `ema montecarlo` and `ema tune` end to end
//! ([`montecarlo`], their figures and report: [`mc_figures`]).

pub mod design_map;
pub mod fault_matrix;
pub mod figures;
pub mod info;
pub mod mc_figures;
pub mod mc_plan;
pub mod montecarlo;
pub mod paper;
pub mod report;
pub mod reproduce;
