//! What a run shows and writes: progress lines, probes, state dumps and snapshots (VTU/PVTU/
//! PVD for ParaView).
pub mod dump;
pub mod probes;
pub mod progress;
pub mod vtk;
