//! What every panel is given (after Rerun's `ViewerContext`): the live model, which it changes
//! only through the session's methods; the window's settings, which it reads; and a list of
//! actions it asks of the app (a setting changed, a pane shown, a picture taken), which the app
//! applies after the frame. So a panel writes its own state and asks for the rest: it cannot
//! write another panel's state, nor the window's settings behind the others' backs.

use eframe::egui;

use prsviz_core::simulate::PdGains;
use prsviz_render::{Camera, IciColormap};

use super::panels::plots::PlotTab;
use super::session::Session;
use super::state::{InspectorTab, Settings, Theme};
use super::workbench::Pane;

/// What a panel asks of the app; applied by the app after the frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// The 3D view's camera.
    SetCamera(Camera),
    SetTheme(Theme),
    /// Whether the 3D view draws design A as a ghost.
    SetGhost(bool),
    /// The folder pictures are written to (absolute, checked to exist by the View panel).
    SetOutputDir(String),
    /// The plot shown when there is room for one only.
    SetPlotTab(PlotTab),
    SetInspectorTab(InspectorTab),
    /// Brings a pane to the front (opening it if it was closed).
    ShowPane(Pane),
    /// Save the whole window as it is on screen (`S`).
    WindowShot,
    /// Write the headless still of this view, with the window's camera.
    RenderStill,
}

/// A panel's view of the window for one frame.
pub struct PanelContext<'a> {
    /// The live model: read it, and change it through its methods (each keeps it consistent).
    pub session: &'a mut Session,
    /// How the window shows the model, as it was when the frame began.
    pub settings: &'a Settings,
    /// The ICI's colour scale (the 3D view's, the map's).
    pub colormap: &'a IciColormap,
    /// The Simulate tab's slider PD gains (the crosstalk map is of them).
    pub gains: PdGains,
    /// The window's frame, for the panels that draw with its GPU (none in some tests).
    pub frame: Option<&'a eframe::Frame>,
    /// What the panels asked this frame (a field beside the session, so that a closure that
    /// holds the session can still ask: [`PanelContext::act`] is the same).
    pub actions: &'a mut Vec<Action>,
}

impl<'a> PanelContext<'a> {
    pub fn new(
        session: &'a mut Session,
        settings: &'a Settings,
        colormap: &'a IciColormap,
        gains: PdGains,
        frame: Option<&'a eframe::Frame>,
        actions: &'a mut Vec<Action>,
    ) -> Self {
        Self {
            session,
            settings,
            colormap,
            gains,
            frame,
            actions,
        }
    }

    /// Asks the app for `action`, after the frame.
    pub fn act(&mut self, action: Action) {
        self.actions.push(action);
    }
}

/// A panel: its own state, and one way to draw it.
pub trait Panel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>);
}
