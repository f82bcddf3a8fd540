//! What a preset changes from the shipped preset it came from, key by key, in the words
//! `--set` takes: for a link that names the preset and its overrides, and for the line
//! that tells a class the experiment is not the preset its title names.

use super::{shipped, Preset, ShippedPreset};

/// The preset's TOML as `(dotted key, value)` pairs: a table's fields one by one, other
/// values (arrays of tables) whole; the name and description left out.
fn flat(p: &Preset) -> Vec<(String, toml::Value)> {
    let table: toml::Table = toml::from_str(&p.to_toml()).expect("a preset's TOML reads back");
    let mut out = Vec::new();
    for (k, v) in table {
        match v {
            _ if k == "name" || k == "description" => {}
            toml::Value::Table(t) => {
                out.extend(t.into_iter().map(|(k2, v2)| (format!("{k}.{k2}"), v2)))
            }
            v => out.push((k, v)),
        }
    }
    out
}

/// One difference from the base.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// The dotted key (`controller.tau_c`).
    pub key: String,
    /// Its value here, as TOML writes it; `None`: the base has the field and this preset
    /// does not (a model value back to the plant's).
    pub value: Option<String>,
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.value {
            Some(v) => write!(f, "{} = {v}", self.key),
            None => write!(f, "{} = (none)", self.key),
        }
    }
}

impl Preset {
    /// The shipped preset this one is a copy of, changed or not: `label` when it names
    /// one of this machine, else the shipped preset of this machine with this title.
    pub fn base(&self, label: &str) -> Option<&'static ShippedPreset> {
        let same = |s: &&'static ShippedPreset| {
            Preset::from_toml(s.text, s.name, &[]).is_ok_and(|b| b.machine.id == self.machine.id)
        };
        shipped::shipped(label).filter(same).or_else(|| {
            shipped::SHIPPED.iter().find(|s| {
                // The title, read without building the whole preset first.
                s.text
                    .lines()
                    .find_map(|l| l.strip_prefix("name = "))
                    .and_then(|v| toml::from_str::<toml::Value>(&format!("v = {v}")).ok())
                    .and_then(|t| t.get("v").and_then(|v| v.as_str().map(str::to_string)))
                    .is_some_and(|n| n == self.name)
                    && same(s)
            })
        })
    }

    /// What differs from `base`, in the order of the preset's TOML.
    pub fn changes_from(&self, base: &Preset) -> Vec<Change> {
        let mine = flat(self);
        let theirs = flat(base);
        let mut out: Vec<Change> = mine
            .iter()
            .filter(|(k, v)| theirs.iter().find(|(k2, _)| k2 == k).map(|(_, v2)| v2) != Some(v))
            .map(|(k, v)| Change {
                key: k.clone(),
                value: Some(v.to_string()),
            })
            .collect();
        out.extend(
            theirs
                .iter()
                .filter(|(k, _)| !mine.iter().any(|(k2, _)| k2 == k))
                .map(|(k, _)| Change {
                    key: k.clone(),
                    value: None,
                }),
        );
        out
    }

    /// The `--set` overrides that make this preset from the shipped `base` (checked: the
    /// base with them is this preset, bit for bit), or `None` when no overrides can.
    pub fn overrides_from(&self, base: &ShippedPreset) -> Option<Vec<String>> {
        let b = Preset::from_toml(base.text, base.name, &[]).ok()?;
        let changes = self.changes_from(&b);
        let sets: Vec<String> = changes
            .iter()
            .map(|c| c.value.as_ref().map(|v| format!("{}={v}", c.key)))
            .collect::<Option<_>>()?;
        let again = Preset::from_toml(base.text, base.name, &sets).ok()?;
        (again == *self).then_some(sets)
    }

    /// What differs from the shipped preset it came from (`label`: where it came from), as
    /// `key = value` lines; empty when nothing does or it came from no shipped preset.
    pub fn modified(&self, label: &str) -> Vec<String> {
        self.base(label)
            .and_then(|s| Preset::from_toml(s.text, s.name, &[]).ok())
            .map(|b| {
                self.changes_from(&b)
                    .iter()
                    .map(|c| c.to_string())
                    .collect()
            })
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_changes_from_a_shipped_preset_are_its_overrides_and_make_it_again() {
        let sets = [
            "controller.tau_c=0.9",
            "plant.mp=0.15",
            "initial.theta=0.123456789012345",
            "controller.q=[2.0, 0.5]",
        ];
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let p = Preset::load("cart-pole-stabilize", &sets).unwrap();
        let base = shipped::shipped("cart-pole-stabilize").unwrap();
        assert_eq!(p.base("cart-pole-stabilize").unwrap().name, base.name);
        // Found by its title when the label is no preset's name (a lesson, a link).
        assert_eq!(p.base("lesson: a step").unwrap().name, base.name);
        let got = p.modified("cart-pole-stabilize");
        assert_eq!(got.len(), 4, "{got:?}");
        for want in [
            "controller.tau_c = 0.9",
            "plant.mp = 0.15",
            "initial.theta = 0.123456789012345",
        ] {
            assert!(got.iter().any(|g| g == want), "{want} not in {got:?}");
        }
        let o = p.overrides_from(base).unwrap();
        assert_eq!(Preset::load("cart-pole-stabilize", &o).unwrap(), p);
        // Unchanged: nothing.
        let pristine = Preset::load("cart-pole-stabilize", &[]).unwrap();
        assert!(pristine.modified("cart-pole-stabilize").is_empty());
        assert_eq!(pristine.overrides_from(base).unwrap(), Vec::<String>::new());
        // A preset of another machine under that label is not a copy of it.
        let other = Preset::load("ecp505-stabilize", &[]).unwrap();
        assert!(other.base("cart-pole-stabilize").map(|s| s.name) != Some(base.name));
    }

    #[test]
    fn every_shipped_preset_with_a_change_to_every_setting_comes_back_from_its_overrides() {
        for s in shipped::SHIPPED {
            let mut p = Preset::from_toml(s.text, s.name, &[]).unwrap();
            p.controller.tau_c *= 1.25;
            p.simulation.duration += 1.0;
            p.initial[0] += 0.001;
            p.start_time = 0.5;
            p.plant[0] *= 1.1;
            let o = p
                .overrides_from(s)
                .unwrap_or_else(|| panic!("{}: no overrides", s.name));
            assert!(o.len() >= 5, "{}: {o:?}", s.name);
            assert_eq!(
                Preset::from_toml(s.text, s.name, &o).unwrap(),
                p,
                "{}",
                s.name
            );
        }
    }
}
