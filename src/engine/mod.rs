//! The contact-dynamics engine: discs, walls, material, the cell grid, contact detection, CCP
//! assembly, the world and its Moreau–Jean step, and observables of a world.
//!
//! Everything above this module (scenes, preparation, kneading, studies, output, the CLI) builds
//! worlds and steps them; nothing here knows about those applications.

pub mod assembly;
pub mod cohesion;
pub mod contacts;
pub mod grid;
pub mod material;
pub mod observables;
pub mod particles;
pub mod walls;
pub mod world;
