// adxl335_logger.ino: an ADXL335 on an Arduino UNO (ATmega328P) -> serial CSV.
//
// Prints the harness's log stream (see docs/wiring.md and ../../README.md):
//   # key: value      metadata lines, once after every reset
//   t_ms,x,y,z        the header
//   1234,512,511,614  rows: millis() at the sample, raw 10-bit counts of A0, A1, A2
// `python -m harness log --port PORT --out FILE` records it; `python -m harness
// emulate` plays a virtual copy of this sketch, so keep the two in step (the
// test suite checks that the emulator announces the same keys as this file).
//
// Edit the constants below to match YOUR wiring before uploading, then measure:
// the log must state the supply at the ADXL335's own VS pin and the ADC reference.

// ---- settings ---------------------------------------------------------------
const unsigned int SAMPLE_RATE_HZ = 100;  // samples per second: the one rate constant (1..500)
const unsigned long BAUD = 115200;        // the logger's --baud must match
const char DEVICE[] = "ADXL335";          // what the log's `device` line says
const char SUPPLY_V[] = "3.3";            // volts at the ADXL335 VS pin (the regulator's output on 3.3 V modules)
const char VREF_V[] = "5.0";              // volts at the ADC reference: AVcc (the 5V pin) or, with EXTERNAL_AREF, the AREF pin
const bool EXTERNAL_AREF = false;         // true only when AREF is wired to the sensor's supply (ratiometric, recommended)
const char FIRMWARE[] = "adxl335_logger 1";

// ---- fixed by the hardware ---------------------------------------------------
const uint8_t PIN_X = A0, PIN_Y = A1, PIN_Z = A2;
const uint8_t ADC_BITS = 10;              // the ATmega328P's ADC
const unsigned long PERIOD_US = 1000000UL / SAMPLE_RATE_HZ;

unsigned long next_us;

// The first conversion after the multiplexer switches channels samples a
// hold capacitor still charged from the previous channel; the ADXL335 drives
// its pins through 32 kOhm (above the 10 kOhm the ATmega wants), so read
// twice and keep the second.
int readAxis(uint8_t pin) {
  analogRead(pin);
  return analogRead(pin);
}

void announce() {
  Serial.print(F("# device: "));   Serial.println(DEVICE);
  Serial.print(F("# adc_bits: ")); Serial.println(ADC_BITS);
  Serial.print(F("# vref: "));     Serial.println(VREF_V);
  Serial.print(F("# supply: "));   Serial.println(SUPPLY_V);
  Serial.print(F("# rate_hz: "));  Serial.println(SAMPLE_RATE_HZ);
  Serial.print(F("# firmware: ")); Serial.println(FIRMWARE);
  Serial.println(F("t_ms,x,y,z"));
}

void setup() {
  // Before any analogRead: with AREF driven externally, the DEFAULT reference
  // would short AVcc to the AREF pin inside the chip.
  if (EXTERNAL_AREF) analogReference(EXTERNAL);
  Serial.begin(BAUD);
  announce();
  next_us = micros();
}

void loop() {
  unsigned long now = micros();
  if ((long)(now - next_us) < 0) return;  // wrap-safe "not yet"
  next_us += PERIOD_US;
  // Fell more than a period behind (a too high rate for the baud rate):
  // resume the schedule from now instead of sending a burst.
  if ((long)(now - next_us) > (long)PERIOD_US) next_us = now + PERIOD_US;

  unsigned long t_ms = millis();
  int x = readAxis(PIN_X);
  int y = readAxis(PIN_Y);
  int z = readAxis(PIN_Z);
  Serial.print(t_ms); Serial.print(',');
  Serial.print(x);    Serial.print(',');
  Serial.print(y);    Serial.print(',');
  Serial.println(z);  // println ends the line with "\r\n"
}
