//! The flow loop's clock: when a run has reached `time.end`, and the step that gets it there.

/// Whether simulated time `t` has reached the case's `end` (to 1e-12 of it: the last step is
/// cut to land on `end`, and its sum of steps may fall short of it by rounding).
pub(super) fn reaches_the_end(t: f64, end: f64) -> bool {
    t >= end * (1.0 - 1e-12)
}

/// The step from `t` with the Courant step `courant_dt` (eq. 28), cut so that the run ends at
/// `end` exactly, without a sliver of a step.
///
/// - More than one Courant step left: the Courant step, but where a whole one would leave
///   less than half of one to the end (and more than the end's rounding tolerance), half of
///   what is left, so that the last two steps are equal and each longer than half a Courant
///   step.
/// - At most one Courant step left: what is left.
///
/// Why not simply the Courant step, then what is left: the projection answers each step's
/// divergence error in that step's time, so a step's pressure scales as 1/dt beside its
/// steady part (the HS source is `(rho / (n0 dt)) Dn/Dt`, ECS's density term goes as
/// 1/dt^2). A last step of 4.4e-6 s after steps of 2e-4 s put the §4.4 jet's pressure at D at
/// 16.8 kPa where its steady value is 0.8 kPa, in a sample that the noise figure reads (the
/// run of docs/jets.md's `jets-fine-collisions`, HL, seed 1, before this cut). Where a whole
/// step leaves half a step or more, or the steps land on `end` (a constant `dt_max` that
/// divides it), every step is what it was.
pub(super) fn step_towards_the_end(t: f64, courant_dt: f64, end: f64) -> f64 {
    let remaining = end - t;
    if remaining <= courant_dt || reaches_the_end(t + courant_dt, end) {
        return courant_dt.min(remaining);
    }
    if remaining - courant_dt < 0.5 * courant_dt {
        return 0.5 * remaining;
    }
    courant_dt
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps from `t` to `end` with a constant Courant step: the steps taken.
    fn march(mut t: f64, courant_dt: f64, end: f64) -> Vec<f64> {
        let mut steps = Vec::new();
        while !reaches_the_end(t, end) {
            let dt = step_towards_the_end(t, courant_dt, end);
            assert!(dt > 0.0 && dt <= courant_dt, "{dt}");
            steps.push(dt);
            t += dt;
        }
        assert!((t - end).abs() <= 1e-12 * end, "ends at {t}, not {end}");
        steps
    }

    #[test]
    fn a_sliver_before_the_end_is_shared_by_the_last_two_steps() {
        // 1.0 s from 0.999595642 s in steps of 2e-4: two whole steps would leave 4.4e-6 s
        let steps = march(0.999_595_642, 2e-4, 1.0);
        assert_eq!(steps.len(), 3);
        assert_eq!(steps[0], 2e-4);
        assert!((steps[1] - steps[2]).abs() < 1e-15, "{steps:?}");
        assert!(steps[1] > 1e-4 && steps[1] < 1.5e-4, "{steps:?}");
    }

    #[test]
    fn a_step_that_leaves_half_a_step_or_more_is_kept() {
        // 0.7 of a step left after the whole one: the old cut, a last step of 1.4e-4 s
        let steps = march(1.0 - 3.4e-4, 2e-4, 1.0);
        assert_eq!(steps.len(), 2);
        assert_eq!(steps[0], 2e-4);
        assert!((steps[1] - 1.4e-4).abs() < 1e-12, "{steps:?}");
    }

    #[test]
    fn steps_that_land_on_the_end_are_unchanged() {
        // a constant dt_max dividing end (the tanks' 2e-5 s to 0.4 s, the jets' 2e-4 s to
        // 1 s): the steps of the plain cut `min(courant_dt, end - t)`, to the last bit
        for (courant_dt, end) in [(2e-5, 0.4), (2e-4, 1.0), (5e-4, 4.0)] {
            let (mut t, mut plain) = (0.0, Vec::new());
            while !reaches_the_end(t, end) {
                let dt = f64::min(courant_dt, end - t);
                plain.push(dt);
                t += dt;
            }
            assert_eq!(march(0.0, courant_dt, end), plain);
            assert_eq!(plain.len() as f64, (end / courant_dt).round());
        }
    }

    #[test]
    fn no_step_falls_below_half_a_courant_step_from_any_start() {
        for k in 0..1000 {
            let t = 1.0 - 1e-3 * (k as f64 + 0.5) / 1000.0;
            let steps = march(t, 2e-4, 1.0);
            let shortest = steps.iter().copied().fold(f64::INFINITY, f64::min);
            // a start closer than one step to the end leaves one step, of what is left
            assert!(
                steps.len() == 1 || shortest > 1e-4 - 1e-15,
                "from {t}: {steps:?}"
            );
        }
    }
}
