//! Messages made for the API, put in words for the pages: interval notation ("(0, 1500]
//! kg") becomes "more than 0 and at most 1,500 kg", code spans (`` `mass_kg` ``) become
//! quotes, and a field's name (`mass_kg`, `needs.peak_force_n.max`) becomes words.
//!
//! The API keeps its exact messages (scripts and tests read them); only the pages reword.

/// A number as people write it: thousands separated by commas ("1,500", "10,000"),
/// decimals kept as given ("0.3").
pub fn thousands(number: &str) -> String {
    let (sign, rest) = match number.strip_prefix('-') {
        Some(r) => ("-", r),
        None => ("", number),
    };
    let (int, frac) = match rest.split_once('.') {
        Some((i, f)) => (i, Some(f)),
        None => (rest, None),
    };
    if int.len() <= 3 || !int.bytes().all(|b| b.is_ascii_digit()) {
        return number.to_string();
    }
    let mut out = String::with_capacity(int.len() + int.len() / 3);
    for (i, c) in int.chars().enumerate() {
        if i > 0 && (int.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    match frac {
        Some(f) => format!("{sign}{out}.{f}"),
        None => format!("{sign}{out}"),
    }
}

/// How many excluded horses break one rule, as a sentence for a therapist: "8,523 horses
/// are too light for this rider …" (no rule names from the API).
pub fn excluded_count(criterion: crate::model::matching::Criterion, count: usize) -> String {
    use crate::model::matching::Criterion::*;
    let one = count == 1;
    let (is, has) = if one { ("is", "has") } else { ("are", "have") };
    let what = match criterion {
        Prediction => format!("{has} nothing predicted yet: no trial of them or of their breed"),
        LoadRatio => format!("{is} too light for this rider: the rider would weigh more than the allowed percentage of the horse's mass"),
        Breed => format!("{is} not of a breed asked for"),
        Source => format!("{has} a prediction that does not come from the kind of data asked for"),
        Soundness => format!("{is} not known to be sound: uneven between left and right, or not yet recorded on both sides"),
        HorseHeightM => format!("{is} outside the height asked for"),
        Demo => format!("{is} made-up demo horses, left out as asked"),
        soft => format!(
            "{} the target for {}",
            if one { "misses" } else { "miss" },
            super::view::criterion_words(soft).to_lowercase()
        ),
    };
    let n = thousands(&count.to_string());
    format!("{n} {} {what}", if one { "horse" } else { "horses" })
}

/// `(low, high]`-style interval at the start of `s`: (open low, low, high, open high,
/// bytes used).
fn interval(s: &str) -> Option<(bool, &str, &str, bool, usize)> {
    let open_low = match s.as_bytes().first()? {
        b'(' => true,
        b'[' => false,
        _ => return None,
    };
    let close = s.find([']', ')'])?;
    let (low, high) = s[1..close].split_once(',')?;
    let (low, high) = (low.trim(), high.trim());
    let is_num = |t: &str| !t.is_empty() && t.parse::<f64>().is_ok_and(f64::is_finite);
    if !is_num(low) || !is_num(high) {
        return None;
    }
    Some((open_low, low, high, &s[close..close + 1] == ")", close + 1))
}

fn interval_words(open_low: bool, low: &str, high: &str, open_high: bool) -> String {
    let (low, high) = (thousands(low), thousands(high));
    match (open_low, open_high) {
        (false, false) => format!("from {low} to {high}"),
        (true, false) => format!("more than {low} and at most {high}"),
        (false, true) => format!("at least {low} and less than {high}"),
        (true, true) => format!("more than {low} and less than {high}"),
    }
}

/// A field's name in words: `mass_kg` → "mass", `needs.peak_force_n.max` → "peak force,
/// at most" (units and the request's nesting dropped).
pub fn field_words(name: &str) -> String {
    let mut parts: Vec<&str> = name.split('.').collect();
    if parts.first() == Some(&"needs") && parts.len() > 1 {
        parts.remove(0);
    }
    let bound = match parts.last() {
        Some(&"min") if parts.len() > 1 => Some("at least"),
        Some(&"max") if parts.len() > 1 => Some("at most"),
        _ => None,
    };
    if bound.is_some() {
        parts.pop();
    }
    let joined = parts.join(" ");
    let mut words: Vec<&str> = joined.split(['_', ' ']).filter(|w| !w.is_empty()).collect();
    const UNITS: &[&str] = &["kg", "m", "n", "s", "hz", "pct", "years", "mm"];
    while words.len() > 1 && words.last().is_some_and(|w| UNITS.contains(w)) {
        words.pop();
    }
    let mut out = words.join(" ");
    if let Some(b) = bound {
        out = format!("{out}, {b}");
    }
    out
}

/// Whether `s` reads like a field name rather than a value: lower-case words joined by
/// `_` or `.` (`mass_kg`, `needs.peak_force_n.max`).
fn is_field_name(s: &str) -> bool {
    (s.contains('_') || s.contains('.'))
        && s.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'.')
        && s.bytes().next().is_some_and(|b| b.is_ascii_lowercase())
}

/// `message` in words (see the module's doc).
pub fn plain(message: &str) -> String {
    let mut out = String::with_capacity(message.len() + 16);
    let mut rest = message;
    while let Some(ch) = rest.chars().next() {
        if ch == '`' {
            if let Some(end) = rest[1..].find('`') {
                let inner = &rest[1..1 + end];
                if is_field_name(inner) {
                    out.push('“');
                    out.push_str(&field_words(inner));
                    out.push('”');
                } else {
                    out.push('“');
                    out.push_str(inner);
                    out.push('”');
                }
                rest = &rest[end + 2..];
                continue;
            }
        }
        if ch == '(' || ch == '[' {
            if let Some((ol, lo, hi, oh, used)) = interval(rest) {
                // "a value in (0, 1500]" reads "a value more than 0 and at most 1,500".
                if out == "in " {
                    out.clear();
                } else if out.ends_with(" in ") {
                    out.truncate(out.len() - 3);
                }
                out.push_str(&interval_words(ol, lo, hi, oh));
                rest = &rest[used..];
                continue;
            }
        }
        out.push(ch);
        rest = &rest[ch.len_utf8()..];
    }
    out
}

/// When a trial was uploaded, to the minute (UTC): `2026-05-14 10:30`.
pub fn uploaded_at(created_at: &str) -> String {
    created_at.get(..16).unwrap_or(created_at).replace('T', " ")
}

/// A trial's name for people: its file's name, else when it was uploaded (never its id).
pub fn trial_name(file_name: Option<&str>, created_at: &str) -> String {
    match file_name {
        Some(f) if !f.trim().is_empty() => f.to_string(),
        _ => format!("Trial of {}", uploaded_at(created_at)),
    }
}

/// The side a trial saw, in words: "None" for a phone recording, which sees no side.
pub fn side_words(side: &Option<crate::model::Side>) -> String {
    match side {
        Some(crate::model::Side::Left) => "Left",
        Some(crate::model::Side::Right) => "Right",
        None => "None",
    }
    .to_string()
}

/// A back-model coefficient (`ks1`, …, docs/model.md#back-model) in words, its thesis symbol after:
/// "Shoulder pattern spring (ks1)"; `per` goes after the kind ("spring per kg").
pub fn coefficient_words(symbol: &str, per: &str) -> String {
    let kind = if symbol.starts_with('k') {
        "spring"
    } else {
        "damper"
    };
    let place = if symbol.get(1..2) == Some("s") {
        "Shoulder"
    } else {
        "Hip"
    };
    let part = if symbol.ends_with('1') {
        "pattern"
    } else {
        "offset"
    };
    format!("{place} {part} {kind}{per} ({symbol})")
}

/// The weight of a mass of `mass_kg`, N (standard gravity, as the model uses).
pub fn weight_n(mass_kg: f64) -> f64 {
    mass_kg * crate::model::STANDARD_GRAVITY_M_S2
}

/// A peak force set beside the weight it lifts: "474 N, up to 7 % above the rider's weight
/// (441 N) at each step". `whose`: "the rider's weight"; `weight`: that weight in words. The
/// percentage is of the peak as shown (whole newtons), so that it reads back from the page.
fn peak_beside(peak_n: f64, weight: f64, whose: &str, weight_words: String) -> String {
    let shown = peak_n.round();
    let peak = thousands(&format!("{shown:.0}"));
    if !(weight > 0.0 && shown.is_finite()) {
        return format!("{peak} N");
    }
    let above = ((shown / weight - 1.0) * 100.0).round();
    if above >= 1.0 {
        format!("{peak} N, up to {above:.0} % above {whose} ({weight_words}) at each step")
    } else {
        format!("{peak} N, about {whose} ({weight_words})")
    }
}

/// A rider's peak force beside the rider's weight: "474 N, up to 7 % above the rider's
/// weight (441 N) at each step".
pub fn rider_peak(peak_n: f64, rider_mass_kg: f64) -> String {
    let w = weight_n(rider_mass_kg);
    peak_beside(
        peak_n,
        w,
        "the rider's weight",
        format!("{} N", thousands(&format!("{w:.0}"))),
    )
}

/// A force range set beside the weight it swings about: "156 N, a swing of 35 % of the
/// rider's weight in each step". `whose`: "the rider's weight".
fn range_beside(range_n: f64, weight: f64, whose: &str) -> String {
    let shown = range_n.round();
    let range = thousands(&format!("{shown:.0}"));
    if !(weight > 0.0 && shown.is_finite()) {
        return format!("{range} N");
    }
    format!(
        "{range} N, a swing of {:.0} % of {whose} in each step",
        shown / weight * 100.0
    )
}

/// A rider's force range beside the rider's weight.
pub fn rider_range(range_n: f64, rider_mass_kg: f64) -> String {
    range_beside(range_n, weight_n(rider_mass_kg), "the rider's weight")
}

/// "the 12 kg load's weight", "the 12.5 kg load's weight": whose weight a force under a
/// load is set beside.
fn load_weight_words(load_kg: f64) -> String {
    let kg = format!("{load_kg:.1}");
    let kg = kg.strip_suffix(".0").unwrap_or(&kg);
    format!("the {kg} kg load's weight")
}

/// A force range under a load beside the load's weight.
pub fn load_range(range_n: f64, load_kg: f64) -> String {
    range_beside(range_n, weight_n(load_kg), &load_weight_words(load_kg))
}

/// A peak force under a load beside the load's weight: "140 N, up to 19 % above the 12 kg
/// load's weight (117.7 N) at each step".
pub fn load_peak(peak_n: f64, load_kg: f64) -> String {
    let w = weight_n(load_kg);
    peak_beside(peak_n, w, &load_weight_words(load_kg), format!("{w:.1} N"))
}

/// A rider's mass as a share of a horse's, as the pages write it: "23 % of the horse's mass".
pub fn share_of_horse(ratio: f64) -> String {
    format!("{} of the horse's mass", percent(ratio))
}

/// A share (0.2) as a whole percentage ("20 %").
pub fn percent(ratio: f64) -> String {
    format!("{:.0} %", ratio * 100.0)
}

/// The model's reason for leaving out a horse too light for the rider ("the rider (70 kg) is
/// 0.231 of the horse's mass (303 kg), above the allowed 0.2") in percentages: "the rider
/// (70 kg) is 23 % of the horse's mass (303 kg), above the allowed 20 %". `None` when the
/// message is not of that form.
pub fn load_reason(message: &str) -> Option<String> {
    let (head, rest) = message.split_once(") is ")?;
    let (ratio, rest) = rest.split_once(" of the horse's mass (")?;
    let (mass, allowed) = rest.split_once("), above the allowed ")?;
    let ratio: f64 = ratio.trim().parse().ok()?;
    let allowed: f64 = allowed.trim().parse().ok()?;
    let shown = if (ratio * 100.0).round() == (allowed * 100.0).round() {
        format!("{:.1} %", ratio * 100.0)
    } else {
        percent(ratio)
    };
    Some(format!(
        "{head}) is {shown} of the horse's mass ({mass}), above the allowed {}",
        percent(allowed)
    ))
}

/// A horse's intensity on a page (docs/model.md#intensity): its one word from the fixed
/// thresholds, then its place among the herd as a separate fact ("Gentle. Gentler than 7
/// of the 8 other horses here.").
pub fn intensity(
    bands: crate::model::bands::HorseBands,
    position: Option<crate::model::bands::HerdPosition>,
) -> String {
    let mut word = bands.word().word().to_string();
    word[..1].make_ascii_uppercase();
    match position.map(herd_position) {
        Some(p) => format!("{word}. {p}."),
        None => format!("{word}."),
    }
}

/// A horse's place among the others by dynamic load factor, in words.
pub fn herd_position(p: crate::model::bands::HerdPosition) -> String {
    let others = if p.others == 1 {
        "the other horse here".to_string()
    } else {
        format!("the {} other horses here", p.others)
    };
    match p.gentler_than {
        0 => format!("None of {others} moves its rider more"),
        k if k == p.others => format!("Gentler than all of {others}"),
        k => format!("Gentler than {k} of {others}"),
    }
}

/// What the intensity words mean, for the pages that show them.
/// The thresholds are the model's cuts ([`crate::model::bands`]), written as percentages.
pub fn intensity_note() -> String {
    use crate::model::bands::{DYNAMIC_LOAD_FACTOR_CUTS as D, RANGE_PER_WEIGHT_CUTS as R};
    format!(
        "Gentle, moderate and strong come from fixed thresholds, the same for every herd, so a horse keeps its word when others are added: by how far the peak force rises above the weight carried (gentle below {:.0} %, strong above {:.0} %) and by how far the force swings in a stride (gentle below {:.0} %, strong above {:.0} % of that weight). A horse's word is the stronger of the two. Its place among the horses here is a separate fact, which changes as the herd does.",
        (D.lower - 1.0) * 100.0,
        (D.upper - 1.0) * 100.0,
        R.lower * 100.0,
        R.upper * 100.0
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_intensity_note_writes_the_model_s_cuts_as_percentages() {
        // docs/model.md#intensity: DLF 1.19 and 1.26 (19 % and 26 % above the weight),
        // range 0.38 and 0.52 of the weight.
        let note = intensity_note();
        assert!(
            note.contains("gentle below 19 %, strong above 26 %"),
            "{note}"
        );
        assert!(
            note.contains("gentle below 38 %, strong above 52 % of that weight"),
            "{note}"
        );
    }

    #[test]
    fn a_peak_is_set_beside_the_weight_it_lifts() {
        // 45 kg: 441.3 N; 474 / 441.3 = 1.074.
        assert_eq!(
            rider_peak(474.2, 45.0),
            "474 N, up to 7 % above the rider's weight (441 N) at each step"
        );
        assert_eq!(
            load_peak(140.0, 12.0),
            "140 N, up to 19 % above the 12 kg load's weight (117.7 N) at each step"
        );
    }

    #[test]
    fn the_load_reason_reads_in_percent() {
        assert_eq!(
            load_reason(
                "the rider (70 kg) is 0.231 of the horse's mass (303 kg), above the allowed 0.2"
            )
            .as_deref(),
            Some("the rider (70 kg) is 23 % of the horse's mass (303 kg), above the allowed 20 %")
        );
        assert_eq!(load_reason("something else"), None);
    }

    #[test]
    fn intervals_read_as_words_with_thousands_separated() {
        assert_eq!(
            plain("600000 kg is out of range: give a value in (0, 1500] kg"),
            "600000 kg is out of range: give a value more than 0 and at most 1,500 kg"
        );
        assert_eq!(plain("in [0, 60] years"), "from 0 to 60 years");
        assert_eq!(plain("[0.3, 5)"), "at least 0.3 and less than 5");
        assert_eq!(plain("(0, 10000)"), "more than 0 and less than 10,000");
        assert_eq!(plain("see (the file) [1]"), "see (the file) [1]");
    }

    #[test]
    fn code_spans_become_quotes_and_field_names_words() {
        assert_eq!(
            plain("`name` must not be empty"),
            "“name” must not be empty"
        );
        assert_eq!(plain("`mass_kg` is required"), "“mass” is required");
        assert_eq!(
            plain("`needs.dynamic_load_factor.max` is below its min"),
            "“dynamic load factor, at most” is below its min"
        );
        assert_eq!(plain("`x` is not a number"), "“x” is not a number");
        assert_eq!(plain("a lone ` stays"), "a lone ` stays");
        assert_eq!(field_words("speed_m_s"), "speed");
        assert_eq!(field_words("grf_threshold_n"), "grf threshold");
    }

    #[test]
    fn excluded_counts_are_sentences_that_agree_with_their_number() {
        use crate::model::matching::Criterion;
        assert_eq!(
            excluded_count(Criterion::HorseHeightM, 1),
            "1 horse is outside the height asked for"
        );
        assert_eq!(
            excluded_count(Criterion::Prediction, 8523),
            "8,523 horses have nothing predicted yet: no trial of them or of their breed"
        );
        assert!(excluded_count(Criterion::LoadRatio, 2).starts_with("2 horses are too light"));
    }

    #[test]
    fn thousands_are_separated_only_in_whole_numbers_of_four_digits_or_more() {
        assert_eq!(thousands("1500"), "1,500");
        assert_eq!(thousands("999"), "999");
        assert_eq!(thousands("1234567.5"), "1,234,567.5");
        assert_eq!(thousands("-10000"), "-10,000");
        assert_eq!(thousands("1e5"), "1e5");
    }
}
