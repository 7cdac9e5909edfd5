//! What a run shows and writes: progress lines, probes, state dumps, snapshots (VTU/PVTU/
//! PVD for ParaView) and PNG plots.
pub mod dump;
pub mod plot;
pub mod plot_data;
mod plot_draw;
pub mod probes;
pub mod progress;
pub mod vtk;
