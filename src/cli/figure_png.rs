//! Drawing a [`Figure`] as a PNG (native only): plotters into an RGB buffer, text in the Ubuntu
//! font egui bundles (no system fonts needed), encoded with the png crate.

use std::path::Path;

use plotters::prelude::*;

use crate::analysis::figures::{Figure, FigureKind};

pub const WIDTH_PX: u32 = 1200;
pub const HEIGHT_PX: u32 = 760;

const FONT: &str = "sans-serif";

/// Series colours (colour-blind-safe Okabe–Ito order).
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

fn register_font() -> Result<(), String> {
    plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|_| "the bundled Ubuntu font could not be read".to_owned())
}

/// The figure drawn into an RGB8 buffer of `WIDTH_PX × HEIGHT_PX`.
pub fn render_rgb(figure: &Figure) -> Result<Vec<u8>, String> {
    register_font()?;
    let mut buffer = vec![255u8; (WIDTH_PX * HEIGHT_PX * 3) as usize];
    {
        let root =
            BitMapBackend::with_buffer(&mut buffer, (WIDTH_PX, HEIGHT_PX)).into_drawing_area();
        draw(figure, &root).map_err(|e| format!("{}: {e}", figure.id))?;
        root.present().map_err(|e| format!("{}: {e}", figure.id))?;
    }
    Ok(buffer)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw(figure: &Figure, root: &Area<'_>) -> Result<(), Box<dyn std::error::Error>> {
    root.fill(&WHITE)?;
    let (x_range, y_range) = ranges(figure);
    let chart_area = draw_title(figure, root)?;
    if figure.kind == FigureKind::Intervals {
        draw_intervals(figure, &chart_area, x_range, y_range)
    } else {
        draw_lines_or_points(figure, &chart_area, x_range, y_range)
    }
}

/// The title and the formula above the chart; the area left for the chart.
fn draw_title<'a>(
    figure: &Figure,
    root: &Area<'a>,
) -> Result<Area<'a>, Box<dyn std::error::Error>> {
    let (title_area, chart_area) = root.split_vertically(70);
    title_area.draw(&Text::new(
        figure.title.clone(),
        (20, 10),
        (FONT, 30).into_font().color(&BLACK),
    ))?;
    title_area.draw(&Text::new(
        figure.formula.clone(),
        (20, 44),
        (FONT, 20).into_font().color(&RGBColor(70, 70, 70)),
    ))?;
    Ok(chart_area)
}

/// Points joined by lines with their intervals as vertical bars; x logarithmic when it spans
/// a decade or more (and is positive).
fn draw_intervals(
    figure: &Figure,
    area: &Area<'_>,
    x_range: std::ops::Range<f64>,
    y_range: std::ops::Range<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    let xs = figure
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p[0]));
    let (lo, hi) = xs.fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let y_range = {
        let bars = figure.series.iter().flat_map(|s| s.bars.iter()).flatten();
        let (blo, bhi) = bars
            .filter(|v| v.is_finite())
            .fold((y_range.start, y_range.end), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        blo..bhi
    };
    let n = figure.series.len();
    if lo > 0.0 && hi / lo >= 10.0 {
        let x_log = (lo / 1.3..hi * 1.3).log_scale();
        let mut chart = chart_builder(area).build_cartesian_2d(x_log, y_range)?;
        // Series side by side (the CSV keeps the true x): 4 % apart on the log axis.
        fill_intervals(figure, &mut chart, |i, x| x * 1.04f64.powf(dodge(i, n)))
    } else {
        let step = 0.01 * (x_range.end - x_range.start);
        let mut chart = chart_builder(area).build_cartesian_2d(x_range, y_range)?;
        fill_intervals(figure, &mut chart, |i, x| x + step * dodge(i, n))
    }
}

/// The chart's margins and label areas, the same for every figure.
fn chart_builder<'a, 'b>(area: &'a Area<'b>) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80);
    builder
}

/// The mesh, every series of an intervals figure (series `i`'s x placed by `at(i, x)`) and
/// the legend.
fn fill_intervals<'a, X, Y>(
    figure: &Figure,
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, Y>>,
    at: impl Fn(usize, f64) -> f64,
) -> Result<(), Box<dyn std::error::Error>>
where
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    mesh_of(figure, &mut chart.configure_mesh())?;
    for (i, series) in figure.series.iter().enumerate() {
        draw_interval_series(chart, series, PALETTE[i % PALETTE.len()], |x| at(i, x))?;
    }
    legend_of(&mut chart.configure_series_labels())?;
    Ok(())
}

/// Series `i` of `n`'s offset in steps from the centre: −0.5, 0.5 for two.
fn dodge(i: usize, n: usize) -> f64 {
    i as f64 - 0.5 * (n as f64 - 1.0)
}

/// One series of an intervals figure: its line, its points and their bars, each x placed by
/// `at`.
fn draw_interval_series<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    series: &crate::analysis::figures::Series,
    colour: RGBColor,
    at: impl Fn(f64) -> f64,
) -> Result<(), Box<dyn std::error::Error>>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
    DB::ErrorType: 'static,
{
    let points: Vec<(f64, f64)> = series.points.iter().map(|p| (at(p[0]), p[1])).collect();
    chart
        .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
        .label(series.name.as_str())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
    chart.draw_series(points.iter().map(|&p| Circle::new(p, 5, colour.filled())))?;
    chart.draw_series(points.iter().zip(&series.bars).map(|(p, [low, high])| {
        ErrorBar::new_vertical(p.0, *low, p.1, *high, colour.stroke_width(2), 12)
    }))?;
    Ok(())
}

/// The axis labels and grid every figure has.
fn mesh_of<'a, 'b, DB: DrawingBackend + 'a, X, Y>(
    figure: &Figure,
    mesh: &mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>,
) -> Result<(), Box<dyn std::error::Error>>
where
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    DB::ErrorType: 'static,
{
    mesh.x_desc(figure.x_label.as_str())
        .y_desc(figure.y_label.as_str())
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&|x| tick_label(*x))
        .y_label_formatter(&|y| tick_label(*y))
        .draw()?;
    Ok(())
}

/// The legend box every figure has.
fn legend_of<'a, 'b, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    labels: &mut plotters::chart::SeriesLabelStyle<'a, 'b, DB, CT>,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    labels
        .label_font((FONT, 18))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

fn draw_lines_or_points(
    figure: &Figure,
    chart_area: &Area<'_>,
    x_range: std::ops::Range<f64>,
    y_range: std::ops::Range<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut chart = chart_builder(chart_area).build_cartesian_2d(x_range, y_range)?;
    mesh_of(figure, &mut chart.configure_mesh())?;
    for (i, series) in figure.series.iter().enumerate() {
        let colour = colour_of(figure, i);
        let points = series.points.iter().map(|[x, y]| (*x, *y));
        let drawn = match figure.kind {
            FigureKind::Lines if series.dashed => {
                chart.draw_series(DashedLineSeries::new(points, 10, 6, colour.stroke_width(2)))?
            }
            FigureKind::Lines => {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?
            }
            FigureKind::Scatter | FigureKind::Intervals => {
                chart.draw_series(points.map(|p| Circle::new(p, 3, colour.mix(0.7).filled())))?
            }
        };
        let dashed = series.dashed;
        drawn.label(series.name.as_str()).legend(move |(x, y)| {
            // Two strokes with a gap for a dashed series, one joined stroke for a solid one.
            let style = colour.stroke_width(3);
            let (end, start) = if dashed { (9, 15) } else { (12, 12) };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (end, 0)], style)
                + PathElement::new(vec![(start, 0), (24, 0)], style)
        });
    }
    legend_of(&mut chart.configure_series_labels())?;
    Ok(())
}

/// Series `i`'s colour: solid and dashed series count through the palette separately.
fn colour_of(figure: &Figure, i: usize) -> RGBColor {
    let dashed = figure.series[i].dashed;
    let rank = figure.series[..i]
        .iter()
        .filter(|s| s.dashed == dashed)
        .count();
    PALETTE[rank % PALETTE.len()]
}

/// A tick value without float noise or a negative zero.
fn tick_label(x: f64) -> String {
    let rounded = (x * 1e6).round() / 1e6;
    if rounded == 0.0 {
        "0".to_owned()
    } else {
        format!("{rounded}")
    }
}

/// Axis ranges covering every finite point, padded by 5 % (and above, where the legend sits,
/// 25 % plus 5 % for each series beyond the fourth).
fn ranges(figure: &Figure) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for [px, py] in figure.series.iter().flat_map(|s| s.points.iter()) {
        if px.is_finite() && py.is_finite() {
            x = (x.0.min(*px), x.1.max(*px));
            y = (y.0.min(*py), y.1.max(*py));
        }
    }
    let pad = |(lo, hi): (f64, f64), top: f64| {
        if !lo.is_finite() {
            return 0.0..1.0;
        }
        let span = if hi > lo { hi - lo } else { 1.0 };
        (lo - 0.05 * span)..(hi + top * span)
    };
    let legend = 0.25 + 0.05 * figure.series.len().saturating_sub(4) as f64;
    (pad(x, 0.05), pad(y, legend))
}

/// Write the figure as `DIR/<id>.png` and `DIR/<id>.csv`.
pub fn write(figure: &Figure, dir: &Path) -> Result<(), String> {
    let rgb = render_rgb(figure)?;
    let png_path = dir.join(format!("{}.png", figure.id));
    let name = png_path.display().to_string();
    let file = std::fs::File::create(&png_path).map_err(|e| format!("{name}: {e}"))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), WIDTH_PX, HEIGHT_PX);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("{name}: {e}"))?;
    writer
        .write_image_data(&rgb)
        .map_err(|e| format!("{name}: {e}"))?;
    writer.finish().map_err(|e| format!("{name}: {e}"))?;
    let csv_path = dir.join(format!("{}.csv", figure.id));
    std::fs::write(&csv_path, figure.to_csv()).map_err(|e| format!("{}: {e}", csv_path.display()))
}
