//! The words the window explains itself with: the hover texts of the readouts and the help
//! window's glossary (shared, so that both say the same).

/// One sentence on each quantity, for the readouts' tooltips and the glossary.
pub const ICI_HELP: &str = "Inertia coupling index, 1 − exp(−δ): how much of the leg's \
    joint-space inertia couples to the other legs (0 none, towards 1 strong).";
pub const DOMINANCE_HELP: &str = "Diagonal dominance M_i = |M_g(i,i)| − Σ|M_g(i,j)|: the ICI is \
    meaningful only where it is positive.";
pub const DET_J_HELP: &str = "Determinant of the Jacobian J = ∂h/∂(α, β, z): zero at a \
    singularity, where the platform can move with the actuators locked.";
pub const WARNING_HELP: &str = "The ICI is not meaningful where J is near-singular, beyond its \
    singularity (det J of the other sign from home), or where M_i ≤ 0.";

/// What the help window says of simulate mode.
pub const SIMULATION_HELP: &str = "The Simulate tab integrates the mechanism forward in \
time under PD control of every slider (K_p, K_d), PD with the off-diagonal inertia fed \
forward (decoupled), or computed torque with the gains matched, each model's payload \
possibly wrong, in slow motion by default. A leg's button moves its set-point, at once or \
over the rise time: under PD the other two legs move although theirs stay (the crosstalk, \
whose peaks the Simulation pane shows); decoupled control lowers it for a move with a rise \
time; computed torque with the exact model moves no other leg. A load \
on the platform, set at any time, makes the sliders sag until the loops hold it. The pose \
controls are locked while it runs.";
