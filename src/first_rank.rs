//! Input that rank 0 alone reads, sending what it found to the other ranks: the case file
//! (`chlmps run`), a restart's checkpoint (src/cli/restart.rs) and the `CHLMPS_*`
//! environment variables that steer a run ([`var`]). So only rank 0's host needs to see the
//! files, and every rank meets a refusal at the same point, with rank 0's message, and takes
//! the same path. Before, each rank read them itself, and a rank that could not see a file
//! (a host without the shared file system, another working directory) stopped while the
//! others waited for it in their next collective call, for ever; a variable that reached
//! some ranks only (`mpirun` passes the launching shell's environment to the ranks on its
//! own host, and to other hosts only what `-x` names) sent the ranks into different
//! collective calls, where they also waited for ever.

use crate::domain::exchange::broadcast_vec;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// The first byte of what rank 0 sends: what it read follows, or why it could not.
const READ: u8 = 1;
const REFUSED: u8 = 0;

/// Rank 0's `read` (which it passes, and the other ranks do not: `None`), on every rank: the
/// bytes it read, or the reason it could not. Collective.
pub fn share(
    world: &SimpleCommunicator,
    read: Option<Result<Vec<u8>, String>>,
) -> Result<Vec<u8>, String> {
    assert_eq!(
        read.is_some(),
        world.rank() == 0,
        "rank 0, and only rank 0, reads"
    );
    if world.size() == 1 {
        return read.expect("rank 0 read");
    }
    let mut message = match read {
        Some(Ok(bytes)) => [vec![READ], bytes].concat(),
        Some(Err(refusal)) => [&[REFUSED], refusal.as_bytes()].concat(),
        None => Vec::new(),
    };
    broadcast_vec(world, 0, &mut message);
    match message.split_first() {
        Some((&READ, bytes)) => Ok(bytes.to_vec()),
        Some((_, refusal)) => Err(String::from_utf8_lossy(refusal).into_owned()),
        None => unreachable!("rank 0 sends a tag byte at least"),
    }
}

/// [`share`] for a text file's contents (`read` returns them as a `String`).
pub fn share_text(
    world: &SimpleCommunicator,
    read: Option<Result<String, String>>,
) -> Result<String, String> {
    share(world, read.map(|result| result.map(String::into_bytes)))
        .map(|bytes| String::from_utf8(bytes).expect("rank 0 read it as UTF-8 text"))
}

/// The environment variable `name` as rank 0 sees it, on every rank (`None` where unset;
/// a value that is not Unicode is read lossily). Collective.
pub fn var(world: &SimpleCommunicator, name: &str) -> Option<String> {
    let read = (world.rank() == 0).then(|| {
        std::env::var_os(name)
            .map(|value| value.to_string_lossy().into_owned())
            .ok_or_else(String::new)
    });
    share_text(world, read).ok()
}
