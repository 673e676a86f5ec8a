//! What the boat measures of the water: the [`Parameter`]s and their
//! units, a [`Reading`] with a [`Quality`] flag per parameter, and the
//! Atlas Scientific EZO circuits that read them ([`ezo`]).
//!
//! A reading never carries a silent zero: a parameter with no probe is
//! [`Quality::NotFitted`], one whose probe failed is
//! [`Quality::SensorError`] (its value NaN), and one the circuit read
//! outside the range its datasheet gives is [`Quality::OutOfRange`] (the
//! value kept, for the record). Only [`Quality::Ok`] values are maps'.

pub mod ezo;
pub mod sample;

/// How many parameters a reading holds.
pub const PARAMETERS: usize = 5;

/// A water-quality parameter the boat can measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case"))]
pub enum Parameter {
    /// Water temperature (EZO-RTD), °C.
    Temperature,
    /// pH (EZO-pH).
    Ph,
    /// Dissolved oxygen (EZO-DO), mg/L.
    DissolvedOxygen,
    /// Oxidation-reduction potential (EZO-ORP), mV.
    Orp,
    /// Electrical conductivity (EZO-EC), µS/cm.
    Conductivity,
}

impl Parameter {
    /// Every parameter, in the order of a reading (temperature first: the
    /// others are compensated with it).
    pub const ALL: [Parameter; PARAMETERS] = [
        Parameter::Temperature,
        Parameter::Ph,
        Parameter::DissolvedOxygen,
        Parameter::Orp,
        Parameter::Conductivity,
    ];

    /// Its place in a reading.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The short name a ground station shows (MAVLink `NAMED_VALUE_FLOAT`
    /// names are at most 10 characters) and the shore's column stem.
    pub const fn name(self) -> &'static str {
        match self {
            Parameter::Temperature => "temp",
            Parameter::Ph => "ph",
            Parameter::DissolvedOxygen => "do",
            Parameter::Orp => "orp",
            Parameter::Conductivity => "ec",
        }
    }

    /// What a person calls it, for titles and legends.
    pub const fn label(self) -> &'static str {
        match self {
            Parameter::Temperature => "water temperature",
            Parameter::Ph => "pH",
            Parameter::DissolvedOxygen => "dissolved oxygen",
            Parameter::Orp => "oxidation-reduction potential",
            Parameter::Conductivity => "conductivity",
        }
    }

    /// The parameter a [`name`](Parameter::name) names.
    pub fn from_name(name: &str) -> Option<Parameter> {
        Parameter::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The unit of its values.
    pub const fn unit(self) -> &'static str {
        match self {
            Parameter::Temperature => "°C",
            Parameter::Ph => "pH",
            Parameter::DissolvedOxygen => "mg/L",
            Parameter::Orp => "mV",
            Parameter::Conductivity => "µS/cm",
        }
    }

    /// The range its EZO circuit reads, inclusive (the datasheets' "range"
    /// lines); a value outside is [`Quality::OutOfRange`]. A conductivity
    /// probe in air reads 0, below the circuit's 0.07 µS/cm: flagged.
    pub const fn range(self) -> (f32, f32) {
        match self {
            Parameter::Temperature => (-126.0, 1254.0),
            Parameter::Ph => (0.001, 14.0),
            Parameter::DissolvedOxygen => (0.0, 100.0),
            Parameter::Orp => (-1019.9, 1019.9),
            Parameter::Conductivity => (0.07, 500_000.0),
        }
    }

    /// Whether its circuit corrects its reading for the water temperature
    /// (pH, dissolved oxygen and conductivity do; ORP does not).
    pub const fn temperature_compensated(self) -> bool {
        matches!(
            self,
            Parameter::Ph | Parameter::DissolvedOxygen | Parameter::Conductivity
        )
    }
}

/// How far a parameter's value can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case"))]
pub enum Quality {
    /// Read, and within its circuit's range.
    Ok,
    /// Read, outside its circuit's range (a probe out of the water, a
    /// broken cable, an uncalibrated probe): kept, not mapped.
    OutOfRange,
    /// The probe did not give a value (no answer, an error code, a
    /// garbled reply): the value is NaN.
    SensorError,
    /// No probe of this parameter on the boat.
    NotFitted,
}

/// One parameter's value and its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// NaN unless the quality is [`Quality::Ok`] or [`Quality::OutOfRange`].
    pub value: f32,
    pub quality: Quality,
}

impl Measurement {
    /// No probe of this parameter.
    pub const NOT_FITTED: Measurement = Measurement {
        value: f32::NAN,
        quality: Quality::NotFitted,
    };

    /// The probe failed.
    pub const SENSOR_ERROR: Measurement = Measurement {
        value: f32::NAN,
        quality: Quality::SensorError,
    };

    /// `value` as `parameter`'s circuit read it: [`Quality::Ok`] within its
    /// range, [`Quality::OutOfRange`] outside, [`Quality::SensorError`] if
    /// it is not a finite number.
    pub fn checked(parameter: Parameter, value: f32) -> Measurement {
        let (low, high) = parameter.range();
        let quality = if !value.is_finite() {
            return Measurement::SENSOR_ERROR;
        } else if (low..=high).contains(&value) {
            Quality::Ok
        } else {
            Quality::OutOfRange
        };
        Measurement { value, quality }
    }

    /// The value, if it can be trusted.
    pub fn ok(&self) -> Option<f32> {
        (self.quality == Quality::Ok).then_some(self.value)
    }
}

/// One reading of every parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    measurements: [Measurement; PARAMETERS],
}

impl Default for Reading {
    fn default() -> Self {
        Reading::NONE_FITTED
    }
}

impl Reading {
    /// A boat without probes.
    pub const NONE_FITTED: Reading = Reading {
        measurements: [Measurement::NOT_FITTED; PARAMETERS],
    };

    pub fn get(&self, parameter: Parameter) -> Measurement {
        self.measurements[parameter.index()]
    }

    pub fn set(&mut self, parameter: Parameter, measurement: Measurement) {
        self.measurements[parameter.index()] = measurement;
    }

    /// `parameter`'s value, if it can be trusted.
    pub fn ok(&self, parameter: Parameter) -> Option<f32> {
        self.get(parameter).ok()
    }

    /// Each parameter with its measurement, in [`Parameter::ALL`]'s order.
    pub fn iter(&self) -> impl Iterator<Item = (Parameter, Measurement)> + '_ {
        Parameter::ALL.into_iter().map(|p| (p, self.get(p)))
    }
}
