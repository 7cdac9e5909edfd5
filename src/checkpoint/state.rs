//! [`FlowState`]: what a flow run carries from one step to the next, and its encoding.

use super::codec::{DecodeResult, Decoder, Encoder};
use crate::boundary::OpenBoundaryState;
use crate::output::vtk::{kind_code, kind_from_code};
use crate::particles::{Particles, Vector};

/// The probe series so far (as `ProbeSeries` of the flow loop holds them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProbeState {
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    pub analytic: Vec<Option<Vec<f64>>>,
}

/// The state of a flow run between two steps (see the module docs of [`super`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlowState {
    /// Steps done and the time reached.
    pub step: usize,
    pub t: f64,
    pub next_probe_time: f64,
    pub next_snapshot_time: f64,
    pub next_dump_time: f64,
    /// Counters of the run for summary.json.
    pub max_speed: f64,
    pub corrective_fallbacks: usize,
    pub gradient_fallbacks: usize,
    pub divergence_fallbacks: usize,
    pub shifts_limited: usize,
    pub max_shift: f64,
    /// The KSP iterations of every solve so far.
    pub iterations: Vec<i32>,
    pub probes: ProbeState,
    /// `(time, file relative to the output directory)` of every snapshot so far (the PVD).
    pub snapshots: Vec<(f64, String)>,
    pub open_boundaries: Option<OpenBoundaryState>,
    /// A dam break's front series or an elliptical drop's comparison so far, as the recorder
    /// saves it (`DamBreakFront::saved`, `DropRecorder::saved`: columns of numbers); empty
    /// for tanks and jets.
    pub recorder: Vec<Vec<f64>>,
    /// The decomposition's cuts (`Bisection::encode`) and its imbalance right after the last
    /// balance.
    pub decomposition: Vec<f64>,
    pub settled_imbalance: f64,
    /// Every particle (owned, no halo), sorted by global id.
    pub particles: Particles,
}

impl FlowState {
    pub fn encode(&self, e: &mut Encoder) {
        e.usize(self.step);
        for v in [
            self.t,
            self.next_probe_time,
            self.next_snapshot_time,
            self.next_dump_time,
            self.max_speed,
            self.max_shift,
        ] {
            e.f64(v);
        }
        for n in [
            self.corrective_fallbacks,
            self.gradient_fallbacks,
            self.divergence_fallbacks,
            self.shifts_limited,
        ] {
            e.usize(n);
        }
        e.i32s(&self.iterations);
        e.f64s(&self.probes.times);
        e.usize(self.probes.values.len());
        for (values, analytic) in self.probes.values.iter().zip(&self.probes.analytic) {
            e.f64s(values);
            e.bool(analytic.is_some());
            if let Some(analytic) = analytic {
                e.f64s(analytic);
            }
        }
        e.usize(self.snapshots.len());
        for (time, file) in &self.snapshots {
            e.f64(*time);
            e.str(file);
        }
        e.bool(self.open_boundaries.is_some());
        if let Some(open) = &self.open_boundaries {
            e.f64(open.inflow_bottom);
            e.u64(open.next_id);
            for n in [
                open.released_rows,
                open.initial,
                open.created,
                open.released,
                open.removed,
            ] {
                e.usize(n);
            }
        }
        e.usize(self.recorder.len());
        for column in &self.recorder {
            e.f64s(column);
        }
        e.f64s(&self.decomposition);
        e.f64(self.settled_imbalance);
        let p = &self.particles;
        let n = p.n_owned;
        let component = |values: &[Vector], k: usize| -> Vec<f64> {
            values[..n].iter().map(|v| v[k]).collect()
        };
        e.f64s(&component(&p.position, 0));
        e.f64s(&component(&p.position, 1));
        e.f64s(&component(&p.velocity, 0));
        e.f64s(&component(&p.velocity, 1));
        e.f64s(&p.pressure[..n]);
        e.f64s(&p.pnd[..n]);
        e.bytes(
            &p.kind[..n]
                .iter()
                .map(|&k| kind_code(k))
                .collect::<Vec<u8>>(),
        );
        e.u64s(&p.global_id[..n]);
    }

    pub fn decode(d: &mut Decoder) -> DecodeResult<FlowState> {
        let step = d.usize()?;
        let (t, next_probe_time, next_snapshot_time, next_dump_time, max_speed, max_shift) =
            (d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?);
        let (corrective_fallbacks, gradient_fallbacks, divergence_fallbacks, shifts_limited) =
            (d.usize()?, d.usize()?, d.usize()?, d.usize()?);
        let iterations = d.i32s()?;
        let mut probes = ProbeState {
            times: d.f64s()?,
            ..ProbeState::default()
        };
        for _ in 0..d.usize()? {
            probes.values.push(d.f64s()?);
            probes
                .analytic
                .push(if d.bool()? { Some(d.f64s()?) } else { None });
        }
        let mut snapshots = Vec::new();
        for _ in 0..d.usize()? {
            snapshots.push((d.f64()?, d.str()?));
        }
        let open_boundaries = if d.bool()? {
            Some(OpenBoundaryState {
                inflow_bottom: d.f64()?,
                next_id: d.u64()?,
                released_rows: d.usize()?,
                initial: d.usize()?,
                created: d.usize()?,
                released: d.usize()?,
                removed: d.usize()?,
            })
        } else {
            None
        };
        let mut recorder = Vec::new();
        for _ in 0..d.usize()? {
            recorder.push(d.f64s()?);
        }
        let decomposition = d.f64s()?;
        let settled_imbalance = d.f64()?;
        let (x, y, u, v) = (d.f64s()?, d.f64s()?, d.f64s()?, d.f64s()?);
        let (pressure, pnd, kinds, ids) = (d.f64s()?, d.f64s()?, d.bytes()?, d.u64s()?);
        let n = x.len();
        if [
            y.len(),
            u.len(),
            v.len(),
            pressure.len(),
            pnd.len(),
            kinds.len(),
            ids.len(),
        ]
        .iter()
        .any(|&len| len != n)
        {
            return Err("the particle arrays differ in length".into());
        }
        let mut particles = Particles::with_capacity(n);
        for i in 0..n {
            let kind = kind_from_code(kinds[i])
                .ok_or_else(|| format!("bad particle kind {}", kinds[i]))?;
            let k = particles.push(
                Vector::new(x[i], y[i]),
                Vector::new(u[i], v[i]),
                kind,
                ids[i],
            );
            particles.pressure[k] = pressure[i];
            particles.pnd[k] = pnd[i];
        }
        Ok(FlowState {
            step,
            t,
            next_probe_time,
            next_snapshot_time,
            next_dump_time,
            max_speed,
            corrective_fallbacks,
            gradient_fallbacks,
            divergence_fallbacks,
            shifts_limited,
            max_shift,
            iterations,
            probes,
            snapshots,
            open_boundaries,
            recorder,
            decomposition,
            settled_imbalance,
            particles,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::ParticleKind;

    #[test]
    fn a_state_round_trips_exactly() {
        let mut particles = Particles::new();
        let k = particles.push(
            Vector::new(0.1, 1.0 / 3.0),
            Vector::new(-2e-7, 5.0),
            ParticleKind::Inflow,
            42,
        );
        particles.pressure[k] = 981.0000000001;
        particles.pnd[k] = 6.5;
        let state = FlowState {
            step: 7,
            t: 0.0123,
            divergence_fallbacks: 5,
            iterations: vec![3, 4],
            probes: ProbeState {
                times: vec![0.001],
                values: vec![vec![f64::NAN], vec![2.0]],
                analytic: vec![Some(vec![981.0]), None],
            },
            snapshots: vec![(0.01, "snapshots/step-1.pvtu".into())],
            open_boundaries: Some(OpenBoundaryState {
                inflow_bottom: 0.49,
                next_id: 99,
                released_rows: 2,
                initial: 50,
                created: 40,
                released: 40,
                removed: 3,
            }),
            recorder: vec![vec![0.002, 0.004], vec![1.0, 1.25]],
            decomposition: vec![0.0, 0.3],
            settled_imbalance: 1.01,
            particles,
            ..FlowState::default()
        };
        let mut e = Encoder::default();
        state.encode(&mut e);
        let mut d = Decoder::new(&e.bytes);
        let back = FlowState::decode(&mut d).unwrap();
        d.finish().unwrap();
        assert!(back.probes.values[0][0].is_nan());
        let mut same = back.clone();
        same.probes.values[0][0] = 0.0;
        let mut expected = state.clone();
        expected.probes.values[0][0] = 0.0;
        assert_eq!(same, expected);
    }
}
