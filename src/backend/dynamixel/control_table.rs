//! The control table of the XM540-W270-T/R as data, with every raw↔physical conversion in one
//! place (XM540-W270 e-Manual, "Control Table of EEPROM Area" and "Control Table of RAM Area",
//! `/docs/en/dxl/x/xm540-w270/`).
//!
//! Indirect Address/Data (168–251, 578–661) are not rows of [`XM540_W270`] (112 near-identical
//! items); [`indirect`] describes them and [`item_at`] answers for every address, both kinds.

use std::f64::consts::PI;

/// Model Number(0) of the XM540-W270-T/R (e-Manual control table, initial value 1,120).
pub const XM540_W270_MODEL: u16 = 1120;
/// The robot file's name for the model.
pub const XM540_W270_NAME: &str = "XM540-W270-R";
/// Position resolution: 4096 pulses per revolution (e-Manual specifications, "Resolution").
pub const TICKS_PER_REV: f64 = 4096.0;
/// The tick of the mechanical centre (0 rad): half a turn of 0 ~ 4,095.
pub const CENTRE_TICKS: i32 = 2048;
/// Largest single-turn position (Max Position Limit(48) range 0 ~ 4,095).
pub const MAX_POSITION_TICKS: i32 = 4095;
/// No-load speed at the recommended 12.0 V: 30 rev/min (e-Manual specifications).
pub const NO_LOAD_SPEED_REV_MIN: f64 = 30.0;
/// Operating Mode(11) value of Position Control Mode.
pub const POSITION_CONTROL_MODE: u8 = 3;
/// Operating Mode(11) values the e-Manual lists (current, velocity, position, extended position,
/// current-based position, PWM).
pub const OPERATING_MODES: [u8; 6] = [0, 1, 3, 4, 5, 16];

/// R or RW (e-Manual "Access" column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    Read,
    ReadWrite,
}

/// Where a register lives: EEPROM is writable only with Torque Enable(64) = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Area {
    Eeprom,
    Ram,
}

/// The unit of a register's raw value (e-Manual "Unit" column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// No unit (ids, modes, flags, gains).
    None,
    /// A position, 1 pulse = 360°/4096, 0 rad at tick 2048.
    PositionTicks,
    /// A position offset, 1 pulse = 360°/4096.
    OffsetTicks,
    /// 0.229 rev/min.
    Velocity,
    /// 214.577 rev/min².
    Acceleration,
    /// 2.69 mA.
    Current,
    /// 0.1 V.
    Voltage,
    /// 1 °C.
    Temperature,
    /// 0.113 %.
    Pwm,
    /// 2 µs (Return Delay Time).
    ReturnDelay,
    /// 20 ms (Bus Watchdog).
    Watchdog,
    /// 1 ms (Realtime Tick).
    Millis,
}

/// Raw unit sizes (e-Manual "Unit" column).
pub mod units {
    pub const VELOCITY_REV_MIN: f64 = 0.229;
    pub const ACCELERATION_REV_MIN2: f64 = 214.577;
    pub const CURRENT_A: f64 = 2.69e-3;
    pub const VOLTAGE_V: f64 = 0.1;
    pub const PWM_PERCENT: f64 = 0.113;
    pub const RETURN_DELAY_S: f64 = 2e-6;
    pub const WATCHDOG_S: f64 = 0.020;
}

impl Unit {
    /// The SI unit the physical value is printed in.
    pub fn si_symbol(self) -> &'static str {
        match self {
            Unit::None => "",
            Unit::PositionTicks | Unit::OffsetTicks => "rad",
            Unit::Velocity => "rad/s",
            Unit::Acceleration => "rad/s²",
            Unit::Current => "A",
            Unit::Voltage => "V",
            Unit::Temperature => "°C",
            Unit::Pwm => "%",
            Unit::ReturnDelay | Unit::Watchdog | Unit::Millis => "s",
        }
    }

    /// Raw value → physical value in [`Unit::si_symbol`] units.
    pub fn to_physical(self, raw: i64) -> f64 {
        let r = raw as f64;
        match self {
            Unit::None => r,
            Unit::PositionTicks => ticks_to_rad(raw as i32),
            Unit::OffsetTicks => r * 2.0 * PI / TICKS_PER_REV,
            Unit::Velocity => r * units::VELOCITY_REV_MIN * 2.0 * PI / 60.0,
            Unit::Acceleration => r * units::ACCELERATION_REV_MIN2 * 2.0 * PI / 3600.0,
            Unit::Current => r * units::CURRENT_A,
            Unit::Voltage => r * units::VOLTAGE_V,
            Unit::Temperature => r,
            Unit::Pwm => r * units::PWM_PERCENT,
            Unit::ReturnDelay => r * units::RETURN_DELAY_S,
            Unit::Watchdog => r * units::WATCHDOG_S,
            Unit::Millis => r * 1e-3,
        }
    }
}

/// Servo angle (rad, 0 at the centre) → position ticks, rounded, not clamped.
pub fn rad_to_ticks(angle_rad: f64) -> i32 {
    (angle_rad * TICKS_PER_REV / (2.0 * PI)).round() as i32 + CENTRE_TICKS
}

/// Position ticks → servo angle (rad, 0 at tick 2048).
pub fn ticks_to_rad(ticks: i32) -> f64 {
    f64::from(ticks - CENTRE_TICKS) * 2.0 * PI / TICKS_PER_REV
}

/// Velocity raw value (0.229 rev/min) → rad/s.
pub fn velocity_raw_to_rad_s(raw: i32) -> f64 {
    Unit::Velocity.to_physical(i64::from(raw))
}

/// Baud Rate(8) value → bit/s (e-Manual "Baud Rate(8)", X430/X540 table).
pub fn baud_from_register(value: u8) -> Option<u32> {
    Some(match value {
        0 => 9_600,
        1 => 57_600,
        2 => 115_200,
        3 => 1_000_000,
        4 => 2_000_000,
        5 => 3_000_000,
        6 => 4_000_000,
        7 => 4_500_000,
        _ => return None,
    })
}

/// One control table item.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Register {
    /// snake_case of the e-Manual's data name (`present_position`).
    pub name: &'static str,
    pub address: u16,
    /// Size in bytes: 1, 2 or 4.
    pub size: u16,
    pub access: Access,
    pub area: Area,
    /// Is the raw value two's complement?
    pub signed: bool,
    /// Static raw range (inclusive). Ranges given by other registers (Goal Position within the
    /// position limits, Goal Velocity within ±Velocity Limit, …) are checked by their users.
    pub min: i64,
    pub max: i64,
    /// Factory value where the e-Manual gives one.
    pub initial: Option<i64>,
    pub unit: Unit,
}

impl Register {
    /// Decodes the raw value from little-endian bytes (`bytes.len() == size`).
    pub fn decode(&self, bytes: &[u8]) -> Option<i64> {
        let v = match (self.size, bytes) {
            (1, [a]) => {
                if self.signed {
                    i64::from(*a as i8)
                } else {
                    i64::from(*a)
                }
            }
            (2, [a, b]) => {
                let u = u16::from_le_bytes([*a, *b]);
                if self.signed {
                    i64::from(u as i16)
                } else {
                    i64::from(u)
                }
            }
            (4, [a, b, c, d]) => {
                let u = u32::from_le_bytes([*a, *b, *c, *d]);
                if self.signed {
                    i64::from(u as i32)
                } else {
                    i64::from(u)
                }
            }
            _ => return None,
        };
        Some(v)
    }

    /// Encodes a raw value as `size` little-endian bytes (two's complement, truncated to size).
    pub fn encode(&self, raw: i64) -> Vec<u8> {
        raw.to_le_bytes()[..usize::from(self.size)].to_vec()
    }

    /// The end address (exclusive).
    pub fn end(&self) -> u16 {
        self.address + self.size
    }

    /// Is a write refused while Torque Enable(64) = 1? EEPROM items and (strictly, see
    /// [`indirect`]) the Indirect Address entries.
    pub fn locked_while_torque_on(&self) -> bool {
        self.area == Area::Eeprom || indirect::address_entry(self.address).is_some()
    }
}

// One argument per e-Manual column: the table below reads like the e-Manual's.
#[allow(clippy::too_many_arguments)]
const fn reg(
    name: &'static str,
    address: u16,
    size: u16,
    access: Access,
    signed: bool,
    range: (i64, i64),
    initial: Option<i64>,
    unit: Unit,
) -> Register {
    Register {
        name,
        address,
        size,
        access,
        area: if address < 64 {
            Area::Eeprom
        } else {
            Area::Ram
        },
        signed,
        min: range.0,
        max: range.1,
        initial,
        unit,
    }
}

use Access::{Read as R, ReadWrite as RW};

const U8: (i64, i64) = (0, 255);
const U16: (i64, i64) = (0, 65_535);
const I16: (i64, i64) = (-32_768, 32_767);
const I32: (i64, i64) = (i32::MIN as i64, i32::MAX as i64);
const U32: (i64, i64) = (0, u32::MAX as i64);

/// The XM540-W270-T/R control table, by address.
#[rustfmt::skip]
pub const XM540_W270: &[Register] = &[
    reg("model_number", 0, 2, R, false, U16, Some(1120), Unit::None),
    reg("model_information", 2, 4, R, false, U32, None, Unit::None),
    reg("firmware_version", 6, 1, R, false, U8, None, Unit::None),
    reg("id", 7, 1, RW, false, (0, 252), Some(1), Unit::None),
    reg("baud_rate", 8, 1, RW, false, (0, 7), Some(1), Unit::None),
    reg("return_delay_time", 9, 1, RW, false, (0, 254), Some(250), Unit::ReturnDelay),
    reg("drive_mode", 10, 1, RW, false, (0, 5), Some(0), Unit::None),
    reg("operating_mode", 11, 1, RW, false, (0, 16), Some(3), Unit::None),
    reg("secondary_id", 12, 1, RW, false, (0, 255), Some(255), Unit::None),
    reg("protocol_type", 13, 1, RW, false, (1, 2), Some(2), Unit::None),
    reg("homing_offset", 20, 4, RW, true, (-1_044_479, 1_044_479), Some(0), Unit::OffsetTicks),
    reg("moving_threshold", 24, 4, RW, false, (0, 1023), Some(10), Unit::Velocity),
    reg("temperature_limit", 31, 1, RW, false, (0, 100), Some(80), Unit::Temperature),
    reg("max_voltage_limit", 32, 2, RW, false, (95, 160), Some(160), Unit::Voltage),
    reg("min_voltage_limit", 34, 2, RW, false, (95, 160), Some(95), Unit::Voltage),
    reg("pwm_limit", 36, 2, RW, false, (0, 885), Some(885), Unit::Pwm),
    reg("current_limit", 38, 2, RW, false, (0, 2047), Some(2047), Unit::Current),
    reg("velocity_limit", 44, 4, RW, false, (0, 1023), Some(128), Unit::Velocity),
    reg("max_position_limit", 48, 4, RW, false, (0, 4095), Some(4095), Unit::PositionTicks),
    reg("min_position_limit", 52, 4, RW, false, (0, 4095), Some(0), Unit::PositionTicks),
    reg("external_port_mode_1", 56, 1, RW, false, (0, 3), Some(3), Unit::None),
    reg("external_port_mode_2", 57, 1, RW, false, (0, 3), Some(3), Unit::None),
    reg("external_port_mode_3", 58, 1, RW, false, (0, 3), Some(3), Unit::None),
    reg("startup_configuration", 60, 1, RW, false, (0, 3), Some(0), Unit::None),
    reg("shutdown", 63, 1, RW, false, U8, Some(52), Unit::None),
    reg("torque_enable", 64, 1, RW, false, (0, 1), Some(0), Unit::None),
    reg("led", 65, 1, RW, false, (0, 1), Some(0), Unit::None),
    reg("status_return_level", 68, 1, RW, false, (0, 2), Some(2), Unit::None),
    reg("registered_instruction", 69, 1, R, false, (0, 1), Some(0), Unit::None),
    reg("hardware_error_status", 70, 1, R, false, U8, Some(0), Unit::None),
    reg("velocity_i_gain", 76, 2, RW, false, (0, 16_383), Some(1920), Unit::None),
    reg("velocity_p_gain", 78, 2, RW, false, (0, 16_383), Some(100), Unit::None),
    reg("position_d_gain", 80, 2, RW, false, (0, 16_383), Some(0), Unit::None),
    reg("position_i_gain", 82, 2, RW, false, (0, 16_383), Some(0), Unit::None),
    reg("position_p_gain", 84, 2, RW, false, (0, 16_383), Some(800), Unit::None),
    reg("feedforward_2nd_gain", 88, 2, RW, false, (0, 16_383), Some(0), Unit::None),
    reg("feedforward_1st_gain", 90, 2, RW, false, (0, 16_383), Some(0), Unit::None),
    // Bus Watchdog: 0 clears, 1 ~ 127 arms (20 ms units); the servo writes -1 on expiry.
    reg("bus_watchdog", 98, 1, RW, true, (0, 127), Some(0), Unit::Watchdog),
    reg("goal_pwm", 100, 2, RW, true, (-885, 885), None, Unit::Pwm),
    reg("goal_current", 102, 2, RW, true, (-2047, 2047), None, Unit::Current),
    reg("goal_velocity", 104, 4, RW, true, (-1023, 1023), None, Unit::Velocity),
    reg("profile_acceleration", 108, 4, RW, false, (0, 32_767), Some(0), Unit::Acceleration),
    reg("profile_velocity", 112, 4, RW, false, (0, 32_767), Some(0), Unit::Velocity),
    reg("goal_position", 116, 4, RW, true, I32, None, Unit::PositionTicks),
    reg("realtime_tick", 120, 2, R, false, (0, 32_767), None, Unit::Millis),
    reg("moving", 122, 1, R, false, (0, 1), Some(0), Unit::None),
    reg("moving_status", 123, 1, R, false, U8, Some(0), Unit::None),
    reg("present_pwm", 124, 2, R, true, I16, None, Unit::Pwm),
    reg("present_current", 126, 2, R, true, I16, None, Unit::Current),
    reg("present_velocity", 128, 4, R, true, I32, None, Unit::Velocity),
    reg("present_position", 132, 4, R, true, I32, None, Unit::PositionTicks),
    reg("velocity_trajectory", 136, 4, R, true, I32, None, Unit::Velocity),
    reg("position_trajectory", 140, 4, R, true, I32, None, Unit::PositionTicks),
    reg("present_input_voltage", 144, 2, R, false, U16, None, Unit::Voltage),
    reg("present_temperature", 146, 1, R, false, U8, None, Unit::Temperature),
    reg("backup_ready", 147, 1, R, false, (0, 1), None, Unit::None),
    reg("external_port_data_1", 152, 2, RW, false, U16, None, Unit::None),
    reg("external_port_data_2", 154, 2, RW, false, U16, None, Unit::None),
    reg("external_port_data_3", 156, 2, RW, false, U16, None, Unit::None),
];

/// Size of the control table memory the emulator keeps (up to Indirect Data 56 at 661).
pub const TABLE_BYTES: usize = 662;

/// Looks a register up by name: snake_case, case-insensitive, `-`, ` ` and `_` equivalent
/// (`present_position`, `Present Position`, `present-position`).
pub fn by_name(name: &str) -> Option<&'static Register> {
    let key: String = name
        .chars()
        .map(|c| match c {
            '-' | ' ' => '_',
            c => c.to_ascii_lowercase(),
        })
        .collect();
    XM540_W270.iter().find(|r| r.name == key)
}

/// The register starting at `address`.
pub fn at(address: u16) -> Option<&'static Register> {
    XM540_W270.iter().find(|r| r.address == address)
}

/// The register containing byte `address`.
pub fn containing(address: u16) -> Option<&'static Register> {
    XM540_W270
        .iter()
        .find(|r| r.address <= address && address < r.end())
}

/// The item starting at `address`: a row of [`XM540_W270`] or an Indirect Address/Data entry
/// ([`indirect::register_at`]).
pub fn item_at(address: u16) -> Option<Register> {
    at(address)
        .copied()
        .or_else(|| indirect::register_at(address))
}

/// Indirect Address 1 ~ 56 and Indirect Data 1 ~ 56 (XM540-W270 e-Manual, "Indirect Address,
/// Indirect Data"; `/docs/en/dxl/x/xm540-w270/#indirect-address`).
///
/// Indirect Address k (2 bytes, range 64 ~ 661, RAM only: an EEPROM address cannot be assigned)
/// names the control table byte that Indirect Data k (1 byte) reads and writes. The data
/// inherits the size, range and access of its target: a 4-byte item needs four consecutive
/// entries, written or read together. Factory value of Indirect Address k: the address of
/// Indirect Data k itself, so unmapped entries are plain storage.
///
/// The e-Manual lists the entries in the RAM area, and ROBOTIS confirms that on the X series they
/// are volatile ([DynamixelSDK issue 375](https://github.com/ROBOTIS-GIT/DynamixelSDK/issues/375):
/// "there is no way to change the indirect address mapping value from RAM to EEPROM area in the
/// X-series"): power-up and Reboot reset them, so the
/// backend writes them at every start-up. Whether writing them is locked while torque is on,
/// like EEPROM, the e-Manual does not say; the emulator is strict (Access Error with torque on,
/// see [`Register::locked_while_torque_on`]) and the backend only writes them with torque off.
pub mod indirect {
    use super::{Access, Area, Register, Unit};

    /// Indirect Address 1 and Indirect Data 1.
    pub const ADDRESS_1: u16 = 168;
    pub const DATA_1: u16 = 224;
    /// Indirect Address 29 and Indirect Data 29 (Protocol 2.0 only).
    pub const ADDRESS_29: u16 = 578;
    pub const DATA_29: u16 = 634;
    /// Entries 1 ~ 56.
    pub const COUNT: u16 = 56;
    /// Entries in the first block (1 ~ 28).
    const FIRST_BLOCK: u16 = 28;
    /// Range of an Indirect Address value: the RAM area (64 ~ 661).
    pub const TARGET_RANGE: (i64, i64) = (64, 661);

    /// Address of Indirect Address `k` (1 ~ 56).
    pub const fn address_of(k: u16) -> Option<u16> {
        match k {
            1..=FIRST_BLOCK => Some(ADDRESS_1 + 2 * (k - 1)),
            29..=COUNT => Some(ADDRESS_29 + 2 * (k - 29)),
            _ => None,
        }
    }

    /// Address of Indirect Data `k` (1 ~ 56).
    pub const fn data_of(k: u16) -> Option<u16> {
        match k {
            1..=FIRST_BLOCK => Some(DATA_1 + (k - 1)),
            29..=COUNT => Some(DATA_29 + (k - 29)),
            _ => None,
        }
    }

    /// `k` if `address` is the first byte of Indirect Address `k`.
    pub fn address_entry(address: u16) -> Option<u16> {
        let k = match address {
            a if (ADDRESS_1..DATA_1).contains(&a) => (a - ADDRESS_1) / 2 + 1,
            a if (ADDRESS_29..DATA_29).contains(&a) => (a - ADDRESS_29) / 2 + 29,
            _ => return None,
        };
        (address_of(k) == Some(address)).then_some(k)
    }

    /// `k` if `address` is Indirect Data `k`.
    pub fn data_entry(address: u16) -> Option<u16> {
        match address {
            a if (DATA_1..DATA_1 + FIRST_BLOCK).contains(&a) => Some(a - DATA_1 + 1),
            a if (DATA_29..DATA_29 + (COUNT - FIRST_BLOCK)).contains(&a) => Some(a - DATA_29 + 29),
            _ => None,
        }
    }

    /// The Indirect Address or Indirect Data entry starting at `address`.
    pub fn register_at(address: u16) -> Option<Register> {
        if let Some(k) = address_entry(address) {
            return Some(Register {
                name: "indirect_address",
                address,
                size: 2,
                access: Access::ReadWrite,
                area: Area::Ram,
                signed: false,
                min: TARGET_RANGE.0,
                max: TARGET_RANGE.1,
                initial: data_of(k).map(i64::from),
                unit: Unit::None,
            });
        }
        data_entry(address).map(|_| Register {
            name: "indirect_data",
            address,
            size: 1,
            access: Access::ReadWrite,
            area: Area::Ram,
            signed: false,
            min: 0,
            max: 255,
            initial: Some(0),
            unit: Unit::None,
        })
    }
}

/// Addresses used by role (kept as constants for hot paths and the emulator).
pub mod addr {
    pub const MODEL_NUMBER: u16 = 0;
    pub const FIRMWARE_VERSION: u16 = 6;
    pub const ID: u16 = 7;
    pub const BAUD_RATE: u16 = 8;
    pub const RETURN_DELAY_TIME: u16 = 9;
    pub const OPERATING_MODE: u16 = 11;
    pub const VELOCITY_LIMIT: u16 = 44;
    pub const MAX_POSITION_LIMIT: u16 = 48;
    pub const MIN_POSITION_LIMIT: u16 = 52;
    pub const TORQUE_ENABLE: u16 = 64;
    pub const STATUS_RETURN_LEVEL: u16 = 68;
    pub const REGISTERED_INSTRUCTION: u16 = 69;
    pub const HARDWARE_ERROR_STATUS: u16 = 70;
    pub const BUS_WATCHDOG: u16 = 98;
    pub const GOAL_PWM: u16 = 100;
    pub const GOAL_CURRENT: u16 = 102;
    pub const GOAL_VELOCITY: u16 = 104;
    pub const PROFILE_VELOCITY: u16 = 112;
    pub const GOAL_POSITION: u16 = 116;
    pub const REALTIME_TICK: u16 = 120;
    pub const MOVING: u16 = 122;
    pub const PRESENT_VELOCITY: u16 = 128;
    pub const PRESENT_POSITION: u16 = 132;
    pub const PRESENT_INPUT_VOLTAGE: u16 = 144;
    pub const PRESENT_TEMPERATURE: u16 = 146;
    pub const INDIRECT_ADDRESS_1: u16 = super::indirect::ADDRESS_1;
    pub const INDIRECT_DATA_1: u16 = super::indirect::DATA_1;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_sorted_and_does_not_overlap() {
        for w in XM540_W270.windows(2) {
            assert!(w[0].end() <= w[1].address, "{} / {}", w[0].name, w[1].name);
        }
        assert!(XM540_W270
            .iter()
            .all(|r| usize::from(r.end()) <= TABLE_BYTES));
    }

    #[test]
    fn lookup_by_name_and_address() {
        let p = by_name("Present Position").unwrap();
        assert_eq!((p.address, p.size, p.access), (132, 4, Access::Read));
        assert_eq!(
            by_name("goal-position").unwrap().address,
            addr::GOAL_POSITION
        );
        assert_eq!(at(64).unwrap().name, "torque_enable");
        assert_eq!(containing(134).unwrap().name, "present_position");
        assert_eq!(by_name("return_delay_time").unwrap().area, Area::Eeprom);
        for (name, a) in [
            ("hardware_error_status", addr::HARDWARE_ERROR_STATUS),
            ("torque_enable", addr::TORQUE_ENABLE),
            ("bus_watchdog", addr::BUS_WATCHDOG),
            ("present_velocity", addr::PRESENT_VELOCITY),
            ("max_position_limit", addr::MAX_POSITION_LIMIT),
            ("min_position_limit", addr::MIN_POSITION_LIMIT),
            ("operating_mode", addr::OPERATING_MODE),
        ] {
            assert_eq!(by_name(name).unwrap().address, a, "{name}");
        }
        assert_eq!(
            by_name("model_number").unwrap().initial,
            Some(i64::from(XM540_W270_MODEL))
        );
    }

    #[test]
    fn indirect_entries_match_the_e_manual_addresses() {
        use indirect::*;
        // e-Manual RAM table: Indirect Address 1/28/29/56 at 168/222/578/632, Indirect Data
        // 1/28/29/56 at 224/251/634/661.
        assert_eq!(
            [1, 28, 29, 56].map(address_of),
            [Some(168), Some(222), Some(578), Some(632)]
        );
        assert_eq!(
            [1, 28, 29, 56].map(data_of),
            [Some(224), Some(251), Some(634), Some(661)]
        );
        assert_eq!((address_of(0), data_of(57)), (None, None));
        for k in 1..=COUNT {
            let (a, d) = (address_of(k).unwrap(), data_of(k).unwrap());
            assert_eq!((address_entry(a), data_entry(d)), (Some(k), Some(k)));
            assert_eq!(address_entry(a + 1), None);
            let r = item_at(a).unwrap();
            assert_eq!(
                (r.size, r.initial, r.area),
                (2, Some(i64::from(d)), Area::Ram)
            );
            assert!(r.locked_while_torque_on());
            assert!(!item_at(d).unwrap().locked_while_torque_on());
            assert!(at(a).is_none() && containing(d).is_none());
        }
        assert_eq!(data_entry(252), None);
        assert_eq!(usize::from(data_of(COUNT).unwrap()) + 1, TABLE_BYTES);
    }

    #[test]
    fn conversions() {
        assert_eq!(rad_to_ticks(0.0), 2048);
        assert_eq!(rad_to_ticks(PI), 4096);
        assert!((ticks_to_rad(1024) + PI / 2.0).abs() < 1e-12);
        // 1 raw velocity unit = 0.229 rev/min = 0.0239809 rad/s.
        assert!((velocity_raw_to_rad_s(1) - 0.229 * 2.0 * PI / 60.0).abs() < 1e-12);
        assert!((Unit::Current.to_physical(1000) - 2.69).abs() < 1e-12);
        assert!((Unit::Voltage.to_physical(120) - 12.0).abs() < 1e-12);
        let r = by_name("present_velocity").unwrap();
        assert_eq!(r.decode(&r.encode(-5)), Some(-5));
        assert_eq!(baud_from_register(3), Some(1_000_000));
    }
}
