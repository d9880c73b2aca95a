//! Connection options of the I/O link, shared by every command that talks over it: the
//! controller end (`control`, and any procedure that drives a plant at `--plant HOST:PORT`) and
//! the plant end (`plant-server`). One struct, flattened into each command's arguments.

use std::path::PathBuf;

use anyhow::Context;
use shaketable_rt::{LinkKey, NetworkPlant, NetworkPlantConfig};

/// Options of the UDP I/O link (see docs/protocol.md).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LinkArgs {
    /// File holding the link's shared key (at least 16 bytes; surrounding whitespace is
    /// ignored). With a key every frame carries an HMAC-SHA256 tag and frames without the right
    /// one are dropped; both ends must use the same key. Required by a plant server that
    /// listens beyond loopback.
    #[arg(long, value_name = "PATH", conflicts_with = "link_key_env")]
    pub link_key_file: Option<PathBuf>,
    /// Name of an environment variable holding the link's shared key (instead of
    /// --link-key-file; the key itself never appears on the command line).
    #[arg(long, value_name = "VAR")]
    pub link_key_env: Option<String>,
}

impl LinkArgs {
    /// The shared key, if one was given.
    pub fn key(&self) -> anyhow::Result<Option<LinkKey>> {
        let (bytes, source) = if let Some(path) = &self.link_key_file {
            let bytes = std::fs::read(path)
                .with_context(|| format!("cannot read the link key file {}", path.display()))?;
            warn_if_others_can_read(path);
            (bytes, format!("link key file {}", path.display()))
        } else if let Some(var) = &self.link_key_env {
            let value = std::env::var_os(var)
                .with_context(|| format!("--link-key-env: the environment variable {var} is not set"))?;
            (value.into_encoded_bytes(), format!("environment variable {var}"))
        } else {
            return Ok(None);
        };
        let key = LinkKey::new(bytes.trim_ascii()).with_context(|| format!("the {source}"))?;
        Ok(Some(key))
    }

    /// Connect to the plant at `plant` (HOST:PORT) with `config` plus this link's key, and shake
    /// hands (learns the plant's period, checks the table count).
    pub fn open(&self, plant: &str, config: NetworkPlantConfig) -> anyhow::Result<NetworkPlant> {
        let config = NetworkPlantConfig {
            key: self.key()?,
            ..config
        };
        NetworkPlant::connect(plant, config).with_context(|| format!("cannot reach the plant at {plant}"))
    }
}

#[cfg(unix)]
fn warn_if_others_can_read(path: &std::path::Path) {
    use std::os::unix::fs::PermissionsExt;
    if let Ok(meta) = std::fs::metadata(path)
        && meta.permissions().mode() & 0o077 != 0
    {
        eprintln!(
            "warning: the link key file {} can be read by other users (chmod 600 it)",
            path.display()
        );
    }
}

#[cfg(not(unix))]
fn warn_if_others_can_read(_: &std::path::Path) {}
