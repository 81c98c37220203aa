//! Parameter protocol: PARAM_REQUEST_LIST (paced), PARAM_REQUEST_READ by name or index,
//! PARAM_SET with the vehicle's type/range checks. INT32 values travel bytewise in the
//! float field (PX4 style: the float with the integer's bit pattern).

use crate::autopilot::api::VehicleApi;
use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use mavlink::dialects::common::*;

use super::transport::{Client, Transport};

/// PARAM_VALUEs sent per poll while a list is being streamed (at a 250 Hz control loop
/// that is 1000 per simulated second, and never a burst that floods a socket).
pub const LIST_PER_POLL: usize = 4;

/// Encode a value for the wire: (float field, type).
pub fn encode_value(kind: ParamKind, value: f64) -> (f32, MavParamType) {
    match kind {
        ParamKind::Float => (value as f32, MavParamType::MAV_PARAM_TYPE_REAL32),
        ParamKind::Int => (
            f32::from_bits(value as i32 as u32),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
    }
}

/// Decode a PARAM_SET value: integer wire types are bytewise; REAL32 is the float itself.
pub fn decode_value(v: f32, ty: MavParamType) -> f64 {
    let bits = v.to_bits();
    match ty {
        MavParamType::MAV_PARAM_TYPE_REAL32 | MavParamType::MAV_PARAM_TYPE_REAL64 => f64::from(v),
        MavParamType::MAV_PARAM_TYPE_UINT8 => f64::from(bits as u8),
        MavParamType::MAV_PARAM_TYPE_INT8 => f64::from(bits as u8 as i8),
        MavParamType::MAV_PARAM_TYPE_UINT16 => f64::from(bits as u16),
        MavParamType::MAV_PARAM_TYPE_INT16 => f64::from(bits as u16 as i16),
        MavParamType::MAV_PARAM_TYPE_UINT32 => f64::from(bits),
        _ => f64::from(bits as i32),
    }
}

/// PARAM_VALUE for parameter `index`.
pub fn param_value(store: &ParamStore, index: usize) -> Option<MavMessage> {
    let (def, value): (&ParamDef, f64) = store.at(index)?;
    let (param_value, param_type) = encode_value(def.kind, value);
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value,
        param_count: store.len() as u16,
        param_index: index as u16,
        param_id: def.name.into(),
        param_type,
    }))
}

/// Paced PARAM_REQUEST_LIST answers, one cursor per requesting client.
#[derive(Default)]
pub struct ParamProtocol {
    lists: Vec<(Client, usize)>,
}

fn name_of(id: &mavlink::types::CharArray<16>) -> &str {
    id.to_str().unwrap_or("")
}

impl ParamProtocol {
    /// PARAM_REQUEST_LIST: start (or restart) streaming the table to `from`.
    pub fn on_request_list(&mut self, from: Client) {
        self.lists.retain(|(c, _)| *c != from);
        self.lists.push((from, 0));
    }

    /// PARAM_REQUEST_READ.
    pub fn on_request_read(
        &mut self,
        from: Client,
        m: &PARAM_REQUEST_READ_DATA,
        net: &mut Transport,
        v: &impl VehicleApi,
    ) {
        let store = v.params();
        let index = if m.param_index < 0 {
            store.index_of(name_of(&m.param_id))
        } else {
            Some(m.param_index as usize)
        };
        if let Some(msg) = index.and_then(|i| param_value(store, i)) {
            net.send_to(&from, &msg);
        }
    }

    /// PARAM_SET: apply through the vehicle; echo the (new or unchanged) value on every
    /// link, with a STATUSTEXT to the sender when refused.
    pub fn on_set(
        &mut self,
        from: Client,
        m: &PARAM_SET_DATA,
        net: &mut Transport,
        v: &mut impl VehicleApi,
    ) {
        let name = name_of(&m.param_id);
        let Some(index) = v.params().index_of(name) else {
            net.send_text_to(&from, 4, &format!("unknown parameter {name}"));
            return;
        };
        let value = decode_value(m.param_value, m.param_type);
        let result = v.set_param(name, value);
        if let Some(msg) = param_value(v.params(), index) {
            // Every sender is a known peer, so the broadcast reaches it too.
            net.broadcast(&msg);
        }
        if let Err(e) = result {
            net.send_text_to(&from, 4, &format!("param rejected: {e}"));
        }
    }

    /// Send the next few PARAM_VALUEs of every list in progress.
    pub fn tick(&mut self, net: &mut Transport, store: &ParamStore) {
        for (client, next) in &mut self.lists {
            for _ in 0..LIST_PER_POLL {
                match param_value(store, *next) {
                    Some(msg) => {
                        net.send_to(client, &msg);
                        *next += 1;
                    }
                    None => break,
                }
            }
        }
        self.lists.retain(|(_, next)| *next < store.len());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn int32_is_bytewise_and_round_trips() {
        let (f, t) = encode_value(ParamKind::Int, 1.0);
        assert_eq!(f.to_bits(), 1);
        assert_eq!(t, MavParamType::MAV_PARAM_TYPE_INT32);
        assert_eq!(decode_value(f, t), 1.0);
        let (f, t) = encode_value(ParamKind::Int, -7.0);
        assert_eq!(decode_value(f, t), -7.0);
        let (f, t) = encode_value(ParamKind::Float, 2.5);
        assert_eq!((f, t), (2.5, MavParamType::MAV_PARAM_TYPE_REAL32));
        assert_eq!(decode_value(f, t), 2.5);
    }
}
