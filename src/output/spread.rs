//! `arrivals.svg`: an ensemble plan's arrival in each of its members (MODEL.md §20), the
//! spread beside `plan.svg`'s path over the members' mean current. Each member is a dot at
//! its arrival time; lines mark the mean, the §20 quantiles p10/p50/p90, the worst, the
//! deadline where there is one, and what the reference's route on the mean current gives
//! under the plan's objective.

use plotters::prelude::*;

use super::plot::{Drawn, fitted, whole};
use crate::evaluation::ensemble::EnsembleRecord;

/// The figure for the plan on scenario `name` whose ensemble record is `e`.
pub fn arrivals_svg(name: &str, e: &EnsembleRecord, deadline_s: Option<f64>) -> String {
    let mut svg = String::new();
    let r = draw(name, e, deadline_s, &mut svg);
    whole("arrivals", svg, r)
}

fn draw(name: &str, e: &EnsembleRecord, deadline_s: Option<f64>, svg: &mut String) -> Drawn {
    let h = |t: f64| t / 3600.0;
    let arrivals: Vec<(usize, f64)> = (e.arrival_s.iter().enumerate())
        .filter_map(|(k, t)| t.map(|t| (k, h(t))))
        .collect();
    let marks: Vec<(String, f64, RGBColor)> = [
        ("mean", e.mean_s, RGBColor(31, 119, 180)),
        ("p10", e.p10_s, RGBColor(150, 150, 150)),
        ("p50", e.p50_s, RGBColor(90, 90, 90)),
        ("p90", e.p90_s, RGBColor(150, 150, 150)),
        ("worst", e.worst_s, RGBColor(214, 39, 40)),
        ("deadline", deadline_s, BLACK),
        (
            "reference route on the mean current",
            e.mean_current_route_s,
            RGBColor(255, 127, 14),
        ),
    ]
    .into_iter()
    .filter_map(|(l, t, c)| t.map(|t| (l.to_string(), h(t), c)))
    .collect();
    let all = || {
        arrivals
            .iter()
            .map(|a| a.1)
            .chain(marks.iter().map(|m| m.1))
    };
    let lo = all().fold(f64::INFINITY, f64::min);
    let hi = all().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (lo, hi.max(lo + 0.01))
    } else {
        (0.0, 1.0)
    };
    let pad = 0.08 * (hi - lo);
    let root = SVGBackend::with_string(svg, (900, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let caption = format!(
        "{name}: arrival in each of {} members (objective {})",
        e.members, e.objective
    );
    let (caption, font) = fitted(caption, 900);
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, font)
        .margin(12)
        .x_label_area_size(40)
        .build_cartesian_2d((lo - pad)..(hi + pad), 0.0..1.7)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_y_axis()
        .x_desc("arrival time (h from the start)")
        .x_label_formatter(&|x| format!("{x:.2}"))
        .draw()?;
    for (label, x, c) in &marks {
        let style = c.stroke_width(2);
        chart
            .draw_series([PathElement::new(vec![(*x, 0.02), (*x, 1.0)], style)])?
            .label(format!("{label} {x:.3} h"))
            .legend(move |(px, py)| PathElement::new(vec![(px, py), (px + 18, py)], style));
    }
    // A row per member, so that members arriving together stay apart, below the legend.
    let dot = RGBColor(40, 40, 40);
    let row = |k: usize| (k as f64 + 1.0) / (e.members as f64 + 1.0);
    chart.draw_series(arrivals.iter().map(|&(k, x)| {
        EmptyElement::at((x, row(k)))
            + Circle::new((0, 0), 5, dot.filled())
            + Text::new(format!("member {k}"), (8, -6), ("sans-serif", 12))
    }))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::Evaluation;
    use crate::evaluation::ensemble::EnsembleObjective;

    #[test]
    fn every_member_and_every_mark_is_drawn() {
        let each: Vec<Evaluation> = [3600.0, 7200.0, 5400.0]
            .iter()
            .map(|&t| Evaluation {
                cost_s: t,
                travel_time_s: Some(t),
                failure: None,
                energy_wh: None,
            })
            .collect();
        let e = EnsembleRecord::of(EnsembleObjective::Worst, &each, Some(6000.0));
        let svg = arrivals_svg("three", &e, Some(6000.0));
        assert!(crate::output::plot::incomplete(svg.as_bytes()).is_none());
        for text in [
            "worst 2.000 h",
            "mean 1.500 h",
            "deadline 1.667 h",
            "member 2",
            "objective worst",
        ] {
            assert!(svg.contains(text), "{text}");
        }
    }
}
