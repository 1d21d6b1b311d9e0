//! A closed set of named options (a plot kind, a controller, a feedforward): each front end
//! takes the same names, the command line through clap (its `parse::choice`), Python through
//! [`Choice::from_name`], so no front end keeps a list of its own.

/// A value chosen by name from a fixed list.
pub trait Choice: Copy + Sized + 'static {
    /// Every value, in the order a front end lists them.
    const ALL: &'static [Self];

    /// The name a user types (kebab-case, as the command line and Python take it).
    fn name(self) -> &'static str;

    /// One line on what the value means (the command line's help for it).
    fn help(self) -> &'static str;

    /// The value named `name`, if there is one.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.name() == name)
    }
}
