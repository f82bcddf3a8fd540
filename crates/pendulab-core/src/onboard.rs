//! The controller's side of the loop, as a board runs it: the settings the desktop
//! derives from a preset and sends ([`Settings`]), the controller and estimator built
//! from them ([`Settings::build`]), and one plant step of the controller's work
//! ([`Onboard::step`]: estimate, decide when due, the input, the command through the
//! DAC). The desktop builds its controllers through the same [`Settings`], so a board
//! and the desktop run the same code on the same numbers.
//!
//! The messages of the serial link ([`crate::link`] frames them) are [`ToBoard`] and
//! [`FromBoard`], encoded with `postcard`.

#[allow(unused_imports)]
use crate::prelude::*;

use crate::control::{Controller, DecisionReport, Lqr, Mode, NmpcConfig, SwingUp, SwingUpConfig};
use crate::machine::{self, MachineSpec};
use crate::model::{State, STATE_LEN};
use crate::sensing::estimator::Prior;
use crate::sensing::{quantise, Estimator, SensorsConfig};
use crate::store::{own, Seq, Text};
use serde::{Deserialize, Serialize};

/// Most model parameters a board's settings hold (a machine has at most 11).
pub const BOARD_PARAMS: usize = 16;

/// The link's version: a board answers [`FromBoard::Hello`] with it.
pub const VERSION: u32 = 3;

/// A controller as the desktop sends it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ControllerSettings {
    /// `u = 0`, the section marked every `tau_c`.
    None {
        /// Section period (s).
        tau_c: f64,
    },
    /// The NMPC.
    Nmpc(NmpcSettings),
    /// The LQR.
    Lqr(LqrSettings),
    /// Swing-up, then a catch controller.
    SwingUp {
        /// Its settings.
        config: SwingUpConfig,
        /// The catch controller.
        catch: CatchSettings,
    },
}

/// A swing-up's catch controller as the desktop sends it.
// Settings live while a controller is built: boxing the large variant would allocate,
// which a board cannot.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum CatchSettings {
    /// The NMPC.
    Nmpc(NmpcSettings),
    /// The LQR.
    Lqr(LqrSettings),
}

/// The NMPC as the desktop sends it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NmpcSettings {
    /// Its settings.
    pub config: NmpcConfig,
    /// The family's name (`controller.family`).
    pub family: Text,
}

/// The LQR as the desktop sends it, designed there (its gain is what a board needs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LqrSettings {
    /// The regulator.
    pub lqr: Lqr,
    /// Section period (s).
    pub tau_c: f64,
}

impl NmpcSettings {
    /// The NMPC over `machine` with model parameters `model`.
    fn build(
        &self,
        machine: &'static MachineSpec,
        model: &[f64],
    ) -> Result<Controller, SettingsError> {
        let f = crate::family::by_name(&self.family, self.config.n_params)
            .ok_or_else(|| SettingsError::Family(self.family.clone()))?;
        Ok(Controller::Nmpc((machine.builders.nmpc)(
            model,
            f,
            self.config.clone(),
        )))
    }
}

impl LqrSettings {
    /// The regulator as a controller.
    fn build(&self) -> Controller {
        Controller::Lqr {
            lqr: own(self.lqr.clone()),
            tau_c: self.tau_c,
        }
    }
}

/// An estimator as the desktop sends it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum EstimatorSettings {
    /// The measurement as it is (a sensor for every entry, or none).
    Exact,
    /// Backward differences through a low-pass of `cutoff` Hz.
    Difference {
        /// Cutoff (Hz).
        cutoff: f64,
    },
    /// A Kalman filter (linearised at `linear_at`) or, without it, the EKF.
    Filter {
        /// `(x_f, u_f)` for the linear filter.
        linear_at: Option<([f64; STATE_LEN], f64)>,
        /// Process noise per entry (per `sqrt(s)`).
        process_noise: [f64; STATE_LEN],
        /// The prior's mean.
        prior_mean: [f64; STATE_LEN],
        /// The prior's variance per entry.
        prior_variance: [f64; STATE_LEN],
    },
}

/// What the controller side of the sensing loop needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensingSettings {
    /// The sensors (none: the estimator is handed the true state).
    pub sensors: Option<SensorsConfig>,
    /// The estimator.
    pub estimator: EstimatorSettings,
    /// The actuator's known delay (plant steps), if there is an actuator.
    pub command_delay: Option<u64>,
    /// The DAC's resolution (0: none), if there is an actuator.
    pub dac: Option<f64>,
}

/// Everything a board needs to run a preset's controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// The machine's id (`plant.machine`).
    pub machine: Text,
    /// The controller's model parameters (the description's order).
    pub model: Seq<f64, BOARD_PARAMS>,
    /// The controller.
    pub controller: ControllerSettings,
    /// Sensors, actuator and estimator, if the preset has them.
    pub sensing: Option<SensingSettings>,
    /// The input limit.
    pub input_limit: f64,
    /// The plant step (s).
    pub dt: f64,
}

/// Why settings do not build.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// No machine has this id.
    #[error("machine {0:?} is not one this build knows")]
    Machine(Text),
    /// The model has the wrong number of parameters.
    #[error("the model of {machine} takes {want} parameters, the settings give {got}")]
    Params {
        /// The machine.
        machine: &'static str,
        /// Its parameter count.
        want: usize,
        /// The settings'.
        got: usize,
    },
    /// No family has this name and size.
    #[error("family {0:?} with these parameters is not one this build knows")]
    Family(Text),
}

impl ControllerSettings {
    /// The NMPC, if this is one or catches with one.
    pub fn nmpc(&self) -> Option<&NmpcSettings> {
        match self {
            Self::Nmpc(n)
            | Self::SwingUp {
                catch: CatchSettings::Nmpc(n),
                ..
            } => Some(n),
            Self::None { .. } | Self::Lqr(_) | Self::SwingUp { .. } => None,
        }
    }

    /// The NMPC's settings, if this is one or catches with one.
    pub fn nmpc_config(&self) -> Option<&NmpcConfig> {
        self.nmpc().map(|n| &n.config)
    }

    /// The controller over `machine` with model parameters `model`.
    pub fn build(
        &self,
        machine: &'static MachineSpec,
        model: &[f64],
    ) -> Result<Controller, SettingsError> {
        Ok(match self {
            Self::None { tau_c } => Controller::None { tau_c: *tau_c },
            Self::Nmpc(n) => n.build(machine, model)?,
            Self::Lqr(l) => l.build(),
            Self::SwingUp { config, catch } => {
                let catch = match catch {
                    CatchSettings::Nmpc(n) => n.build(machine, model)?,
                    CatchSettings::Lqr(l) => l.build(),
                };
                Controller::SwingUp(own(SwingUp::new(
                    machine.model(model),
                    config.clone(),
                    catch,
                )))
            }
        })
    }
}

impl SensingSettings {
    /// The estimator over `machine` with model parameters `model` and plant step `dt`.
    pub fn build_estimator(
        &self,
        machine: &'static MachineSpec,
        model: &[f64],
        dt: f64,
    ) -> Estimator {
        let config = self.sensors.unwrap_or_default();
        let n = 2 * machine.dof();
        let estimator = match &self.estimator {
            EstimatorSettings::Exact => Estimator::exact(),
            EstimatorSettings::Difference { cutoff } => {
                Estimator::difference(&config, n, dt, *cutoff)
            }
            EstimatorSettings::Filter {
                linear_at,
                process_noise,
                prior_mean,
                prior_variance,
            } => Estimator::filter(
                machine.model(model),
                linear_at.map(|(x, u)| (State::from(x), u)),
                &config,
                dt,
                process_noise,
                Prior {
                    mean: State::from(*prior_mean),
                    variance: *prior_variance,
                },
            ),
        };
        match self.command_delay {
            Some(d) => estimator.with_command_delay(d),
            None => estimator,
        }
    }
}

impl Settings {
    /// The machine these settings name.
    pub fn machine(&self) -> Result<&'static MachineSpec, SettingsError> {
        let m = machine::by_id(&self.machine)
            .ok_or_else(|| SettingsError::Machine(self.machine.clone()))?;
        if m.params.len() != self.model.len() {
            return Err(SettingsError::Params {
                machine: m.id,
                want: m.params.len(),
                got: self.model.len(),
            });
        }
        Ok(m)
    }

    /// Does a board take these settings? Its sequences and names have fixed capacities
    /// ([`crate::store`]); `Err` names the field, its length and the board's rule.
    #[cfg(feature = "std")]
    pub fn fits_board(&self) -> Result<(), String> {
        use crate::control::BOARD_TARGETS;
        use crate::store::TEXT_CAPACITY;
        let too_long = |field: &str, what: &str, n: usize, most: usize| {
            Err(format!("{field}: {n} {what}; a board takes at most {most}"))
        };
        if self.machine.len() > TEXT_CAPACITY {
            return too_long("plant.machine", "bytes", self.machine.len(), TEXT_CAPACITY);
        }
        if self.model.len() > BOARD_PARAMS {
            return too_long("[model]", "parameters", self.model.len(), BOARD_PARAMS);
        }
        if let Some(n) = self.controller.nmpc() {
            if n.family.len() > TEXT_CAPACITY {
                return too_long("controller.family", "bytes", n.family.len(), TEXT_CAPACITY);
            }
            let targets = n.config.targets.len();
            if targets > BOARD_TARGETS {
                return too_long("controller.targets", "targets", targets, BOARD_TARGETS);
            }
        }
        Ok(())
    }

    /// The controller side these settings describe.
    pub fn build(&self) -> Result<Onboard, SettingsError> {
        let m = self.machine()?;
        let controller = self.controller.build(m, &self.model)?;
        let estimator = self
            .sensing
            .as_ref()
            .map(|s| s.build_estimator(m, &self.model, self.dt));
        Ok(Onboard {
            controller,
            estimator,
            dac: self.sensing.as_ref().and_then(|s| s.dac),
            input_limit: self.input_limit,
        })
    }
}

/// What the controller is handed at a plant step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    /// Plant step `k` (from the run's start).
    pub k: u64,
    /// Time (s).
    pub t: f64,
    /// The sensors' last sample, or the true state without sensors (CSV order).
    #[serde(with = "trimmed")]
    pub x: [f64; STATE_LEN],
    /// The plant step the sample was taken at (with sensors).
    pub instant: u64,
    /// Is `x` a sensors' sample (else the true state)?
    pub sampled: bool,
    /// Did a sample arrive at this step?
    pub arrived: bool,
    /// Is this step a decision instant (the run's schedule)?
    pub due: bool,
}

/// What the controller answers at a plant step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Act {
    /// The state the controller believes, with an estimator (zeros without one: it
    /// believes the reading).
    #[serde(with = "trimmed")]
    pub estimate: [f64; STATE_LEN],
    /// A swing-up's change of mode at this step.
    pub switched: Option<Mode>,
    /// Was this step a decision instant (`due`, or a catch that starts here)?
    pub decided: bool,
    /// The NMPC's decision, if it took one.
    pub decision: Option<DecisionReport>,
    /// The input asked for (before saturation; not finite if the controller failed).
    pub demand: f64,
    /// The command sent (after the limit and the DAC): with sensing only, else `demand`.
    pub command: f64,
    /// The tracked reference for `q_a`, if the controller tracks one.
    pub reference: Option<f64>,
}

/// The controller side of the loop at run time.
pub struct Onboard {
    /// The controller.
    pub controller: Controller,
    /// The estimator (with sensing).
    pub estimator: Option<Estimator>,
    dac: Option<f64>,
    input_limit: f64,
}

/// The command the controller sends for `demand`: within the limit, through the DAC
/// (`resolution > 0`) and within the limit again.
#[inline]
pub fn command(demand: f64, limit: f64, dac: Option<f64>) -> f64 {
    let c = demand.clamp(-limit, limit);
    match dac {
        Some(r) => quantise(c, r).clamp(-limit, limit),
        None => c,
    }
}

impl Onboard {
    /// Keep the NMPC's prediction table if memory allows (see
    /// [`NmpcControl::keep_prediction_table`]): a board calls it once built, before its run.
    ///
    /// [`NmpcControl::keep_prediction_table`]: crate::control::NmpcControl::keep_prediction_table
    pub fn keep_prediction_table(&mut self) -> bool {
        self.controller
            .nmpc_mut()
            .is_some_and(|n| n.keep_prediction_table())
    }

    /// One plant step of the controller's work, in the order a simulation does it.
    /// `clock` is read just before and after a decision (a board's instruction
    /// counter); the second value returned is the difference.
    pub fn step(&mut self, r: &Reading, clock: &mut dyn FnMut() -> u64) -> (Act, u64) {
        let x = State::from(r.x);
        let believed = match &mut self.estimator {
            None => x,
            Some(e) => e.estimate_from(r.k, &x, r.sampled.then_some((&x, r.instant)), r.arrived),
        };
        let switched = self.controller.update(&believed);
        let decided = r.due || switched == Some(Mode::Catch);
        let mut ticks = 0;
        let decision = if decided {
            let start = clock();
            let d = self.controller.decide(&believed, r.t);
            ticks = clock().wrapping_sub(start);
            d
        } else {
            None
        };
        let (demand, reference) = self.controller.input_and_reference(&believed, r.t);
        let command = match &mut self.estimator {
            Some(e) if demand.is_finite() => {
                let c = command(demand, self.input_limit, self.dac);
                e.applied(c);
                c
            }
            _ => demand,
        };
        let reference = reference.map(|p| p.pos);
        let mut estimate = [0.0; STATE_LEN];
        if self.estimator.is_some() {
            estimate.copy_from_slice(believed.as_slice());
        }
        (
            Act {
                estimate,
                switched,
                decided,
                decision,
                demand,
                command,
                reference,
            },
            ticks,
        )
    }
}

/// A state on the link: its entries up to the last that is not `+0.0` (a length, then
/// the entries), so a machine with fewer coordinates than the largest sends fewer bytes
/// (the link's time is mostly bytes). Decoded, the rest are `+0.0` again: the same bits.
mod trimmed {
    use super::STATE_LEN;
    use serde::de::{Error, SeqAccess, Visitor};
    use serde::ser::SerializeSeq;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64; STATE_LEN], s: S) -> Result<S::Ok, S::Error> {
        let n = v
            .iter()
            .rposition(|x| x.to_bits() != 0)
            .map_or(0, |i| i + 1);
        let mut seq = s.serialize_seq(Some(n))?;
        for x in &v[..n] {
            seq.serialize_element(x)?;
        }
        seq.end()
    }

    struct Entries;

    impl<'de> Visitor<'de> for Entries {
        type Value = [f64; STATE_LEN];

        fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
            write!(f, "at most {STATE_LEN} numbers")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut v = [0.0; STATE_LEN];
            let mut n = 0;
            while let Some(x) = seq.next_element::<f64>()? {
                if n == STATE_LEN {
                    return Err(A::Error::invalid_length(n + 1, &self));
                }
                v[n] = x;
                n += 1;
            }
            Ok(v)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; STATE_LEN], D::Error> {
        d.deserialize_seq(Entries)
    }
}

/// A message from the desktop to a board.
// Messages live on the stack for one exchange: boxing the large one would allocate on
// a board, where the run may not.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ToBoard {
    /// Who are you? (answered by [`FromBoard::Hello`]).
    Hello,
    /// The settings of the run (answered by [`FromBoard::Ready`] or an error).
    Settings(Settings),
    /// A plant step (answered by [`FromBoard::Act`]).
    Step(Reading),
    /// The run is over (answered by [`FromBoard::Done`]).
    Finish,
}

/// A [`ToBoard`] as a board reads it: by its variant, with the settings left encoded
/// (a board decodes them in a frame of their own, so the steps' frames stay small).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Incoming<'a> {
    /// [`ToBoard::Hello`].
    Hello,
    /// [`ToBoard::Settings`], still encoded (decode with [`decode_settings`]).
    Settings(&'a [u8]),
    /// [`ToBoard::Step`].
    Step(Reading),
    /// [`ToBoard::Finish`].
    Finish,
}

/// `payload`, a [`ToBoard`] in `postcard`'s encoding (its variant's index, then the
/// variant's content), read by its variant.
pub fn incoming(payload: &[u8]) -> Result<Incoming<'_>, postcard::Error> {
    // The variants' indices, in ToBoard's order (a varint: one byte below 128).
    let (&tag, rest) = payload
        .split_first()
        .ok_or(postcard::Error::DeserializeUnexpectedEnd)?;
    match tag {
        0 => Ok(Incoming::Hello),
        1 => Ok(Incoming::Settings(rest)),
        2 => postcard::from_bytes(rest).map(Incoming::Step),
        3 => Ok(Incoming::Finish),
        _ => Err(postcard::Error::DeserializeBadEnum),
    }
}

/// The settings of an [`Incoming::Settings`].
pub fn decode_settings(bytes: &[u8]) -> Result<Settings, postcard::Error> {
    postcard::from_bytes(bytes)
}

/// A message from a board to the desktop.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum FromBoard {
    /// The board's name and the link's version.
    Hello {
        /// The board (`mps2-an386`).
        board: Text,
        /// [`VERSION`].
        version: u32,
    },
    /// The controller is built.
    Ready,
    /// A step's answer and what it cost.
    Act {
        /// The answer.
        act: Act,
        /// Instructions of the whole step (receiving and answering excluded).
        instructions: u64,
        /// Instructions of the decision (0 without one).
        decision_instructions: u64,
    },
    /// The run's end, with the board's memory.
    Done {
        /// The stack's high-water mark (bytes).
        stack_bytes: u32,
        /// Flash used (bytes).
        flash_bytes: u32,
        /// RAM used by static data, the controller's region included (bytes).
        ram_bytes: u32,
        /// Bytes of the region the controller was placed in (see [`crate::store`]).
        region_bytes: u32,
    },
    /// Something went wrong on the board.
    Error(Text),
}

/// [`FromBoard::Error`]`(text)` in `postcard`'s encoding, written into `out` without
/// allocating (a board's panic handler sends it); the text is cut to fit. Returns the
/// bytes written.
pub fn encode_error(text: &str, out: &mut [u8]) -> usize {
    // The variant's index, then the string's length (a varint) and its bytes.
    const ERROR_VARIANT: u8 = 4;
    if out.len() < 4 {
        return 0;
    }
    let mut n = text.len().min(out.len() - 4).min(16_383);
    while !text.is_char_boundary(n) {
        n -= 1;
    }
    out[0] = ERROR_VARIANT;
    let mut at = 1;
    if n < 128 {
        out[1] = n as u8;
        at += 1;
    } else {
        out[1] = (n as u8 & 0x7F) | 0x80;
        out[2] = (n >> 7) as u8;
        at += 2;
    }
    out[at..at + n].copy_from_slice(&text.as_bytes()[..n]);
    at + n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_encoded_by_hand_is_postcards() {
        for text in ["", "short", &"a long text ".repeat(30), "ünïcödé cut"] {
            let mut buf = [0u8; 300];
            let n = encode_error(text, &mut buf);
            let back: FromBoard = postcard::from_bytes(&buf[..n]).unwrap();
            let FromBoard::Error(got) = back else {
                panic!("not an error: {back:?}")
            };
            assert!(text.starts_with(&got) && (got == text || n == 300 || got.len() + 4 >= 296));
            assert_eq!(
                postcard::to_allocvec(&FromBoard::Error(got.clone())).unwrap(),
                &buf[..n]
            );
        }
    }

    fn reading(x: [f64; STATE_LEN]) -> ToBoard {
        ToBoard::Step(Reading {
            k: 7,
            t: 0.007,
            x,
            instant: 7,
            sampled: false,
            arrived: false,
            due: true,
        })
    }

    proptest::proptest! {
        #[test]
        fn a_state_crosses_the_link_bit_for_bit(
            bits in proptest::array::uniform6(proptest::prop_oneof![
                proptest::num::u64::ANY,
                proptest::strategy::Just(0u64),
                proptest::strategy::Just((-0.0f64).to_bits()),
            ])
        ) {
            let x = bits.map(f64::from_bits);
            let bytes = postcard::to_allocvec(&reading(x)).unwrap();
            let ToBoard::Step(back) = postcard::from_bytes::<ToBoard>(&bytes).unwrap() else {
                panic!("not a step")
            };
            proptest::prop_assert_eq!(back.x.map(f64::to_bits), bits);
            // Only the trailing +0.0 entries are left out.
            let kept = bits.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
            let full = postcard::to_allocvec(&reading([1.0; STATE_LEN])).unwrap();
            proptest::prop_assert_eq!(full.len() - bytes.len(), 8 * (STATE_LEN - kept));
        }
    }

    #[test]
    fn a_message_read_by_its_variant_is_the_message() {
        let preset = crate::preset::Preset::load("ecp505-limit-cycle", &[]).unwrap();
        let settings = preset.onboard_settings();
        let step = Reading {
            k: 3,
            t: 0.003,
            x: [0.1, -0.2, 0.3, 0.0, 0.0, 0.0],
            instant: 2,
            sampled: true,
            arrived: false,
            due: true,
        };
        let bytes = |m: &ToBoard| postcard::to_allocvec(m).unwrap();
        assert_eq!(incoming(&bytes(&ToBoard::Hello)), Ok(Incoming::Hello));
        assert_eq!(incoming(&bytes(&ToBoard::Finish)), Ok(Incoming::Finish));
        assert_eq!(
            incoming(&bytes(&ToBoard::Step(step))),
            Ok(Incoming::Step(step))
        );
        let encoded = bytes(&ToBoard::Settings(settings.clone()));
        let Ok(Incoming::Settings(rest)) = incoming(&encoded) else {
            panic!("not the settings")
        };
        assert_eq!(decode_settings(rest).unwrap(), settings);
        // Nothing, an unknown variant and a cut step are errors.
        assert!(incoming(&[]).is_err());
        assert!(incoming(&[4]).is_err());
        let cut = bytes(&ToBoard::Step(step));
        assert!(incoming(&cut[..cut.len() - 1]).is_err());
    }

    #[test]
    fn a_state_of_too_many_entries_is_refused() {
        let mut bytes = postcard::to_allocvec(&reading([1.0; STATE_LEN])).unwrap();
        // The length prefix follows the variant, k and t: make it one more, add an entry.
        let at = 1 + 1 + 8;
        assert_eq!(bytes[at] as usize, STATE_LEN);
        bytes[at] += 1;
        bytes.splice(at + 1..at + 1, 2.0f64.to_le_bytes());
        assert!(postcard::from_bytes::<ToBoard>(&bytes).is_err());
    }
}
