//! Parsing and the validated network.

use crate::error::{NetworkError, Result};
use crate::file::NetworkFile;
use crate::plant::NetworkPlant;

/// A validated network: the file it came from and its plant at the start design. Every check
/// (names, masses, inertia tensors, directions, internal nodes, free modes, the mass matrix,
/// inert excitations, empty outputs, white-noise feedthrough) has passed.
#[derive(Debug, Clone)]
pub struct Network {
    file: NetworkFile,
    plant: NetworkPlant,
}

impl Network {
    /// Validates a parsed file and builds its plant.
    pub fn from_file(file: NetworkFile) -> Result<Self> {
        let plant = crate::build::build(&file)?;
        Ok(Self { file, plant })
    }

    /// The file as parsed.
    pub fn file(&self) -> &NetworkFile {
        &self.file
    }

    /// The `[network]` name, if any.
    pub fn name(&self) -> Option<&str> {
        self.file.network.name.as_deref()
    }

    /// The generalized plant, the gain structure and every name (see [`NetworkPlant`]).
    pub fn plant(&self) -> Result<NetworkPlant> {
        Ok(self.plant.clone())
    }
}

/// Parses and validates a network file; `source` names the text in messages (a path).
pub fn parse(text: &str, source: &str) -> Result<Network> {
    let file: NetworkFile = toml::from_str(text).map_err(|e| NetworkError::Parse {
        source_name: source.to_string(),
        message: e.to_string(),
    })?;
    Network::from_file(file)
}

/// `true` when the TOML text has a top-level `[network]` table (a network study rather than a
/// vehicle study). Invalid TOML gives `false`.
pub fn is_network_file(text: &str) -> bool {
    text.parse::<toml::Table>()
        .map(|t| t.get("network").is_some_and(|v| v.is_table()))
        .unwrap_or(false)
}
