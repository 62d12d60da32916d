//! The 45° plot of one K measurement (report §4, step 8): fictitious field K1·(DAC − DAC0) on x
//! against the measured change B − B0 on y at DAC−, DAC0, DAC+, with the least-squares line
//! and the 45° reference. After calibration the two lines coincide.

use leptos::html::Canvas;
use leptos::prelude::*;
use plotters::prelude::*;
use plotters_canvas::CanvasBackend;
use taratura_shared::math::k2::ThreePointLine;

use crate::i18n::t;

/// A canvas with the three points, the fit and the 45° line.
#[component]
pub fn K2Plot(
    /// The last measurement's line.
    line: ThreePointLine,
    /// Element id of the canvas.
    id: String,
) -> impl IntoView {
    let canvas = NodeRef::<Canvas>::new();
    Effect::new(move |_| {
        // Labels follow the language.
        let labels = PlotLabels {
            x: t("calibrate.k2.plot_x"),
            y: t("calibrate.k2.plot_y"),
            reference: t("calibrate.k2.plot_45"),
            fit: t("calibrate.k2.plot_fit"),
        };
        if let Some(element) = canvas.get()
            && let Err(e) = draw(element, &line, &labels)
        {
            leptos::logging::warn!("K2 plot failed: {e}");
        }
    });
    view! { <canvas class="k2-plot" id=id node_ref=canvas width="520" height="360"></canvas> }
}

/// The plot's words, in the page's language.
struct PlotLabels {
    x: String,
    y: String,
    reference: String,
    fit: String,
}

fn draw(
    canvas: web_sys::HtmlCanvasElement,
    line: &ThreePointLine,
    labels: &PlotLabels,
) -> Result<(), String> {
    let PlotLabels {
        x: x_label,
        y: y_label,
        reference: reference_label,
        fit: fit_label,
    } = labels;
    let (x_label, y_label, reference_label) =
        (x_label.as_str(), y_label.as_str(), reference_label.clone());
    let backend = CanvasBackend::with_canvas_object(canvas).ok_or("no 2D context")?;
    let root = backend.into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    // Same range on both axes, so that 45° looks like 45°.
    let extent = line
        .points
        .iter()
        .flat_map(|p| [p.fictitious_nt.abs(), p.measured_change_nt.abs()])
        .fold(1.0_f64, f64::max)
        * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(-extent..extent, -extent..extent)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(5)
        .y_labels(5)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()
        .map_err(|e| e.to_string())?;
    let grey = RGBColor(0x8a, 0x93, 0xa3);
    // A wide light band: still visible when the fit lies exactly on it (after calibration).
    let band = RGBColor(0xc9, 0xd3, 0xe0);
    let blue = RGBColor(0x0f, 0x5f, 0xa8);
    let red = RGBColor(0xb3, 0x26, 0x1e);
    chart
        .draw_series(LineSeries::new(
            [(-extent, -extent), (extent, extent)],
            band.stroke_width(8),
        ))
        .map_err(|e| e.to_string())?
        .label(reference_label)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], band.stroke_width(8)));
    let fit = |x: f64| line.slope * x + line.intercept_nt;
    chart
        .draw_series(LineSeries::new(
            [(-extent, fit(-extent)), (extent, fit(extent))],
            blue.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label(format!("{fit_label} {:.4}°", line.angle_deg))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], blue.stroke_width(2)));
    chart
        .draw_series(
            line.points
                .iter()
                .map(|p| Circle::new((p.fictitious_nt, p.measured_change_nt), 6, red.filled())),
        )
        .map_err(|e| e.to_string())?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(grey)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
