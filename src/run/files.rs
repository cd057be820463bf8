//! The growing files a run appends to and a resume continues: checked
//! against the checkpoint before any is changed.

use crate::Error;
use crate::checkpoint::Fnv;
use rheodisk_observe::ProfileFrame;
use std::path::Path;

/// Checks that the first `len` bytes of `profiles.csv` are the ones a
/// checkpoint wrote (their checksum `fnv`; its length alone for a checkpoint
/// written before it was kept), without changing the file; returns their
/// checksum.
pub(super) fn check_profiles(path: &Path, len: u64, fnv: Option<&str>) -> Result<Fnv, Error> {
    let refuse = |what: String| Error::Format {
        path: path.to_owned(),
        message: format!(
            "{what}: it is not the file the checkpoint continues (restore it, or start the run again)"
        ),
    };
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    if (bytes.len() as u64) < len {
        return Err(refuse(format!(
            "holds {} bytes, the checkpoint wrote {len}",
            bytes.len()
        )));
    }
    let hash = Fnv::of(&bytes[..len as usize]);
    match fnv {
        Some(expected) if hash.hex() != expected => Err(refuse(format!(
            "its first {len} bytes differ from those the checkpoint wrote"
        ))),
        _ => Ok(hash),
    }
}

/// Opens `profiles.csv` for appending: a fresh file with its header, or the
/// file of a resumed run (checked by [`check_profiles`], its checksum
/// `checked`) cut back to its length at the checkpoint; returns the length
/// and the checksum so far.
pub(super) fn open_profiles(
    path: &Path,
    resumed_bytes: Option<u64>,
    checked: Option<Fnv>,
) -> Result<(u64, Fnv), Error> {
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    match (resumed_bytes, checked) {
        (Some(len), Some(hash)) if len > 0 => {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(io)?;
            f.set_len(len).map_err(io)?;
            Ok((len, hash))
        }
        _ => {
            let header = format!("{}\n", ProfileFrame::CSV_HEADER);
            std::fs::write(path, &header).map_err(io)?;
            Ok((header.len() as u64, Fnv::of(header.as_bytes())))
        }
    }
}

pub(super) fn append(path: &Path, text: &str) -> Result<(), Error> {
    use std::io::Write;
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)?;
    f.sync_data().map_err(io)
}
