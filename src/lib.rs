//! # kneader
//!
//! 2D contact dynamics (Moreau–Jean / Contact Dynamics) of rigid, round, cohesive particles with
//! Coulomb friction and rolling resistance, the sample preparations and the periodic kneading
//! experiment of Morgeneyer et al., "Can one make a powder forget its history?".
//!
//! Each time step is assembled into a cone complementarity problem ([`ccp_solvers::Ccp`]) and
//! handed to a solver of the `ccp-solvers` crate. Units are those of the paper: length = particle
//! radius r, mass = ρ r³ (unit density, so a disc of radius R has m = π R²), time = 1/|ε̇| during
//! kneading. See `notes/formulation.md` for the equations and sign conventions.

pub mod cli;
pub mod compare;
pub mod engine;
pub mod errors;
pub mod experiment;
pub mod hardcases;
pub mod knead;
pub mod limits;
pub mod output;
pub mod plot;
pub mod prepare;
pub mod scene;
pub mod slurm;
pub mod views;
pub mod vtk;
