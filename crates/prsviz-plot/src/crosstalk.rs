//! The crosstalk experiment: hold a pose under PD control, step one slider's set-point, and
//! watch the other two sliders move although their set-points stay: the inertia coupling of
//! M_g seen in time (the paper's ICI is its static measure).

use anyhow::{Context, Result, bail};
use nalgebra::Vector3;

use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use prsviz_core::simulate::{
    Actuation, Control, Feedforward, PdGains, Reference, SetpointStep, SimulationOptions,
    SimulationSample, Simulator,
};

/// What the experiment is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrosstalkSpec {
    pub pose: Pose,
    pub step: SetpointStep,
    pub gains: PdGains,
    pub duration_secs: f64,
    pub samples: usize,
}

impl CrosstalkSpec {
    /// The defaults (docs/simulation.md, "Crosstalk"): 1 mm on slider 1 at 10 ms, K_p = 2000 N/m, K_d = 4 N·s/m (an
    /// underdamped drive, about 45 Hz and damping ratio 0.3 with the paper's masses, so the
    /// coupling rings), 0.12 s sampled every 0.25 ms.
    pub fn default_at(pose: Pose) -> Self {
        Self {
            pose,
            step: SetpointStep {
                leg: 0,
                delta_m: 1e-3,
                at_secs: 0.01,
                rise_secs: 0.0,
            },
            gains: PdGains {
                kp_n_per_m: [2000.0; 3],
                kd_ns_per_m: [4.0; 3],
            },
            duration_secs: 0.12,
            samples: 481,
        }
    }
}

/// The simulated response with the pose's static analysis.
pub struct Crosstalk {
    pub pose: Pose,
    pub step: SetpointStep,
    pub gains: PdGains,
    pub analysis: StaticAnalysis,
    /// h at the held pose.
    pub held_heights_m: Vector3<f64>,
    pub samples: Vec<SimulationSample>,
    /// The largest |h_j − h_j(held)| of every slider over the run (m).
    pub peak_disturbance_m: [f64; 3],
}

/// Runs the experiment (PD on every slider, the held pose's static forces as feedforward, so
/// nothing moves before the step).
pub fn crosstalk(mech: &Mechanism, spec: &CrosstalkSpec) -> Result<Crosstalk> {
    let analysis = StaticAnalysis::at(mech, spec.pose, &AnalysisOptions::default())
        .context("the held pose is not usable")?;
    if spec.step.at_secs >= spec.duration_secs {
        bail!(
            "the step at t = {} s comes after the end of the run ({} s)",
            spec.step.at_secs,
            spec.duration_secs
        );
    }
    let actuation = Actuation {
        reference: Reference::Hold(spec.pose),
        control: Control::Pd {
            gains: spec.gains,
            feedforward: Feedforward::Reference,
            steps: vec![spec.step],
        },
    };
    // A loop too stiff to simulate is refused before it is (its fastest pole over the run).
    prsviz_core::crosstalk::LinearLoop::at(mech, spec.pose, &spec.gains)?
        .simulable(spec.duration_secs)?;
    let mut sim =
        Simulator::from_reference(mech.clone(), actuation, None, SimulationOptions::default())?;
    let (samples, stop) = sim.run(spec.duration_secs, spec.samples);
    if let Some(e) = stop {
        bail!("the crosstalk simulation stopped: {e}");
    }
    let held = analysis.kinematics.slider_heights_m();
    let peak_disturbance_m = std::array::from_fn(|j| {
        samples
            .iter()
            .map(|s| (s.heights_m[j] - held[j]).abs())
            .fold(0.0, f64::max)
    });
    Ok(Crosstalk {
        pose: spec.pose,
        step: spec.step,
        gains: spec.gains,
        analysis,
        held_heights_m: held,
        samples,
        peak_disturbance_m,
    })
}
