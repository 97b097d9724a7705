//! The scene a command names: a scene file or generator, loaded into memory, or a
//! `.bsp` file, mapped and read in place.

use crate::options::{is_bsp, load_scene, open_bsp};
use ropebsp::{BspFile, Scene, SceneView};
use std::error::Error;

/// A scene named on the command line.
pub enum Source {
    /// A scene file or a built-in generator, loaded.
    Scene(Box<Scene>),
    /// A `.bsp` file, mapped: its scene and structures borrow the mapping.
    File {
        /// The path as given.
        name: String,
        /// The file.
        file: Box<BspFile>,
    },
}

impl Source {
    /// Loads or maps what `spec` names; errors name it.
    pub fn open(spec: &str) -> Result<Source, Box<dyn Error>> {
        Ok(if is_bsp(spec) {
            Source::File { name: spec.to_string(), file: Box::new(open_bsp(spec)?) }
        } else {
            Source::Scene(Box::new(load_scene(spec)?))
        })
    }

    /// The scene, borrowed.
    pub fn view(&self) -> SceneView<'_> {
        match self {
            Source::Scene(s) => s.view(),
            Source::File { file, .. } => file.scene(),
        }
    }

    /// Its name in reports: the scene's, or the file's path.
    pub fn name(&self) -> &str {
        match self {
            Source::Scene(s) => &s.name,
            Source::File { name, .. } => name,
        }
    }

    /// The file, if this is one.
    pub fn file(&self) -> Option<&BspFile> {
        match self {
            Source::Scene(_) => None,
            Source::File { file, .. } => Some(file),
        }
    }
}
