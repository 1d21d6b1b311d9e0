//! The window's panes, laid out by egui_tiles as the Rerun viewer lays out its views: each can be
//! split, tabbed, resized by its edges, closed by its tab's ×, and opened again from the Panes
//! menu; the layout is remembered with the rest of the [`super::state::State`], and "reset
//! layout" brings back [`Layout::default`]. The inspector (left) and the timeline (bottom, full
//! width) are not panes: they are always there.

use eframe::egui;
use egui_tiles::{Linear, LinearDir, SimplificationOptions, Tile, TileId, Tiles, Tree};
use serde::{Deserialize, Serialize};

/// A pane of the window: an enum, so that a layout names what it holds, never an index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Pane {
    /// The mechanism in 3D, coloured by each leg's ICI.
    View3d,
    /// The workspace map over (α, β) at the current z.
    Map,
    /// The live plots (ICI, τ, h along the trajectory).
    Plots,
    /// Designs A and B: both maps, their difference, the index table, the Pareto plot.
    Compare,
    /// Simulate mode's tracking error, now and over the run.
    Simulation,
    /// Every notification of this run.
    Log,
}

impl Pane {
    pub const ALL: [Pane; 6] = [
        Pane::View3d,
        Pane::Map,
        Pane::Plots,
        Pane::Compare,
        Pane::Simulation,
        Pane::Log,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Pane::View3d => "3D view",
            Pane::Map => "Workspace map",
            Pane::Plots => "Plots",
            Pane::Compare => "Designs A and B",
            Pane::Simulation => "Simulation",
            Pane::Log => "Log",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            Pane::View3d => "The mechanism in 3D, each link and slider coloured by its leg's ICI",
            Pane::Map => "The largest ICI over (α, β) at the current z; click or drag to move",
            Pane::Plots => "ICI, actuator forces and slider heights along the trajectory",
            Pane::Compare => {
                "Designs A (pinned) and B (shown): both maps on one scale, their difference, \
                 the global indices, and a designs CSV as a Pareto plot"
            }
            Pane::Simulation => "The sliders' tracking error under PD control in simulate mode",
            Pane::Log => "Every notification of this run, with its time, copyable",
        }
    }
}

/// The panes and their arrangement, remembered between runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Layout(pub Tree<Pane>);

/// The id egui_tiles keys the tree's memory by (unique in the window).
const TREE_ID: &str = "prsviz-panes";

impl Default for Layout {
    /// The 3D view large at the top, with the A/B comparison as a second tab behind it; below,
    /// the map (left) beside the plots, the simulation and the log as tabs. Nothing floats over
    /// the 3D view.
    fn default() -> Self {
        let mut tiles = Tiles::default();
        let view = tiles.insert_pane(Pane::View3d);
        let compare = tiles.insert_pane(Pane::Compare);
        let map = tiles.insert_pane(Pane::Map);
        let plots = tiles.insert_pane(Pane::Plots);
        let simulation = tiles.insert_pane(Pane::Simulation);
        let log = tiles.insert_pane(Pane::Log);
        let top = tiles.insert_tab_tile(vec![view, compare]);
        let map_tabs = tiles.insert_tab_tile(vec![map]);
        let right = tiles.insert_tab_tile(vec![plots, simulation, log]);
        let bottom = tiles.insert_container(Linear::new_binary(
            LinearDir::Horizontal,
            [map_tabs, right],
            0.42,
        ));
        let root =
            tiles.insert_container(Linear::new_binary(LinearDir::Vertical, [top, bottom], 0.6));
        Self(Tree::new(egui::Id::unique(TREE_ID), root, tiles))
    }
}

impl Layout {
    /// An empty layout, to stand in while the real one is drawn.
    pub fn placeholder() -> Self {
        Self(Tree::empty(egui::Id::unique(TREE_ID)))
    }

    /// Whether `pane` is in the layout (it may be a tab behind another).
    pub fn contains(&self, pane: Pane) -> bool {
        self.0.tiles.find_pane(&pane).is_some()
    }

    /// Whether `pane` is drawn now: in the layout and its tab the active one.
    pub fn is_shown(&self, pane: Pane) -> bool {
        self.0
            .tiles
            .find_pane(&pane)
            .is_some_and(|id| self.0.active_tiles().contains(&id))
    }

    /// Brings `pane` to the front: its tab becomes the active one; a closed pane comes back as
    /// a new tab beside the 3D view (or at the root, when the 3D view is closed too).
    pub fn show(&mut self, pane: Pane) {
        if !self.contains(pane) {
            let id = self.0.tiles.insert_pane(pane);
            let beside = self
                .0
                .tiles
                .find_pane(&Pane::View3d)
                .and_then(|v| self.0.tiles.parent_of(v));
            match beside.or(self.0.root) {
                Some(parent) => match self.0.tiles.get_mut(parent) {
                    Some(Tile::Container(c)) => c.add_child(id),
                    _ => self.0.root = Some(self.0.tiles.insert_tab_tile(vec![id])),
                },
                None => self.0.root = Some(self.0.tiles.insert_tab_tile(vec![id])),
            }
        }
        self.0
            .make_active(|_, tile| matches!(tile, Tile::Pane(p) if *p == pane));
    }

    /// Closes `pane` (it can be opened again from the menu).
    pub fn close(&mut self, pane: Pane) {
        if let Some(id) = self.0.tiles.find_pane(&pane) {
            self.0.remove_recursively(id);
        }
    }

    /// The rectangle `pane` was last drawn in (for tests).
    pub fn rect(&self, pane: Pane) -> Option<egui::Rect> {
        let id = self.0.tiles.find_pane(&pane)?;
        self.0.tiles.rect(id)
    }
}

/// How the panes look and behave: every pane has a tab (so it can be dragged, and closed by its
/// ×), and the tree is kept tidy as panes come and go.
pub fn simplification() -> SimplificationOptions {
    SimplificationOptions {
        all_panes_must_have_tabs: true,
        ..Default::default()
    }
}

/// Draws the tree with `draw` for each pane's contents.
pub fn ui(layout: &mut Layout, ui: &mut egui::Ui, draw: &mut dyn FnMut(&mut egui::Ui, Pane)) {
    let mut behavior = Behavior { draw };
    layout.0.ui(&mut behavior, ui);
}

struct Behavior<'a> {
    draw: &'a mut dyn FnMut(&mut egui::Ui, Pane),
}

impl egui_tiles::Behavior<Pane> for Behavior<'_> {
    fn pane_ui(
        &mut self,
        ui: &mut egui::Ui,
        _tile_id: TileId,
        pane: &mut Pane,
    ) -> egui_tiles::UiResponse {
        // A margin inside each pane, as egui's panels have; the 3D view fills its pane.
        if *pane == Pane::View3d {
            (self.draw)(ui, *pane);
        } else {
            egui::Frame::new()
                .inner_margin(egui::Margin::same(6))
                .show(ui, |ui| {
                    ui.set_min_size(ui.available_size());
                    (self.draw)(ui, *pane)
                });
        }
        egui_tiles::UiResponse::None
    }

    fn tab_title_for_pane(&mut self, pane: &Pane) -> egui::WidgetText {
        pane.title().into()
    }

    fn is_tab_closable(&self, _tiles: &Tiles<Pane>, _tile_id: TileId) -> bool {
        true
    }

    fn simplification_options(&self) -> SimplificationOptions {
        simplification()
    }

    fn tab_bar_height(&self, _style: &egui::Style) -> f32 {
        24.0
    }

    fn gap_width(&self, _style: &egui::Style) -> f32 {
        2.0
    }

    fn min_size(&self) -> f32 {
        60.0
    }
}

/// The Panes menu: each pane, checked when it is in the layout (unchecking closes it, checking
/// opens it in front); then "reset layout".
pub fn menu(ui: &mut egui::Ui, layout: &mut Layout) {
    for pane in Pane::ALL {
        let mut open = layout.contains(pane);
        if ui
            .checkbox(&mut open, pane.title())
            .on_hover_text(pane.help())
            .changed()
        {
            if open {
                layout.show(pane);
            } else {
                layout.close(pane);
            }
        }
    }
    ui.separator();
    if ui
        .button("reset layout")
        .on_hover_text("Every pane back where it was when prsviz was installed")
        .clicked()
    {
        *layout = Layout::default();
        ui.close();
    }
}
