"""The logger sketch built for the UNO (tools/build_steps/firmware.py): an AVR ELF and the
Intel HEX a user uploads, made from the one .ino (never a copy), the way the Arduino IDE
builds it; and a clear skip naming the Debian packages when the toolchain is missing."""
from __future__ import annotations

import re
import struct
import subprocess
from pathlib import Path

import pytest
from system_packages import need

from tools.build_steps import firmware

ROOT = Path(__file__).resolve().parent.parent
ELF = ROOT / "build" / "firmware" / "adxl335_logger.elf"
HEX = ELF.with_suffix(".hex")
EM_AVR = 83  # e_machine of an Atmel AVR ELF


@pytest.fixture(scope="module")
def built():
    for package in firmware.missing_avr():
        need(package, False)  # skips naming it (fails where CI requires the packages)
    assert ELF.exists() and HEX.exists(), "build/firmware/ has no firmware: run `python3 build.py build`"
    return ELF, HEX


def _hex_records(path: Path) -> list[bytes]:
    """The records of an Intel HEX file, each checked: ':' + count + address + type + data + checksum."""
    records = []
    for n, line in enumerate(path.read_text().splitlines(), start=1):
        assert line.startswith(":"), f"{path.name} line {n}: {line[:20]!r}"
        raw = bytes.fromhex(line[1:])
        assert raw[0] == len(raw) - 5, f"line {n}: byte count {raw[0]} for {len(raw) - 5} data bytes"
        assert sum(raw) & 0xFF == 0, f"line {n}: bad checksum"
        records.append(raw)
    return records


def test_the_elf_is_avr_code_for_the_uno(built, tmp_path):
    elf, _ = built
    head = elf.read_bytes()[:20]
    assert head[:4] == b"\x7fELF" and head[4] == 1 and head[5] == 1  # 32-bit, little-endian
    assert struct.unpack_from("<H", head, 18)[0] == EM_AVR
    flash, ram = firmware._size(elf)
    assert 1000 < flash <= 32256 and ram <= 2048  # boards.txt: uno.upload.maximum_size / maximum_data_size
    # the sketch's globals and the core's Serial and clock are in it (-flto inlines the sketch's functions)
    syms = subprocess.run(["avr-nm", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    for name in ("next_us", "Serial", "timer0_millis", "main"):
        assert re.search(rf"\b{re.escape(name)}\b", syms), name
    # and what it prints (the F() strings live in flash)
    image = tmp_path / "flash.bin"
    subprocess.run(["avr-objcopy", "-O", "binary", "-j", ".text", "-j", ".data", str(elf), str(image)], check=True)
    flash_image = image.read_bytes()
    for text in (b"# device: ", b"# adc_bits: ", b"# rate_hz: ", b"t_ms,x,y,z", b"adxl335_logger 1", b"ADXL335"):
        assert text in flash_image, text


def test_the_hex_is_the_elf_s_flash_image(built, tmp_path):
    elf, hexfile = built
    records = _hex_records(hexfile)
    assert records[-1][3] == 1  # the end-of-file record
    image = bytearray()
    for r in records:
        if r[3] == 0:
            addr = struct.unpack(">H", r[1:3])[0]
            image[len(image):addr] = b"\xff" * max(0, addr - len(image))
            image[addr:addr + r[0]] = r[4:-1]
    binary = tmp_path / "flash.bin"
    subprocess.run(["avr-objcopy", "-O", "binary", "-R", ".eeprom", str(elf), str(binary)], check=True)
    assert bytes(image) == binary.read_bytes()
    assert image[:2] != b"\xff\xff"  # the reset vector is there (a jmp to __init)


def test_the_sketch_is_compiled_from_its_one_source(built):
    cpp = ROOT / "build" / "firmware" / "sketch" / "adxl335_logger.ino.cpp"
    text = cpp.read_text()
    sketch = firmware.SKETCH.resolve()
    assert text.splitlines()[1] == "#include <Arduino.h>"
    assert f'#include "{sketch}"' in text and f'#line 1 "{sketch}"' in text
    # nothing of the sketch's code is copied: only prototypes are added
    body = sketch.read_text()
    assert "SAMPLE_RATE_HZ" in body and "SAMPLE_RATE_HZ" not in text
    assert set(firmware.prototypes(body)) == {"int readAxis(uint8_t pin);", "void announce();", "void setup();",
                                              "void loop();"}
    for p in firmware.prototypes(body):
        assert p in text


def test_prototypes_are_found_as_the_ide_finds_them():
    src = """
    // void commented(int a) {
    const char *s = "int instring(void) {";
    static inline unsigned long twice(unsigned long x) { return 2 * x; }
    bool ready(int pin, const char *name)
    {
      if (pin) { return true; }
      return false;
    }
    struct P { int method(int a) { return a; } };
    """
    assert firmware.prototypes(src) == ["static inline unsigned long twice(unsigned long x);",
                                        "bool ready(int pin, const char *name);"]


def test_the_flags_are_the_ide_s_for_the_uno():
    flags = " ".join(firmware.COMMON)
    for f in ("-Os", "-mmcu=atmega328p", "-DF_CPU=16000000L", "-DARDUINO=10807", "-DARDUINO_AVR_UNO",
              "-DARDUINO_ARCH_AVR"):
        assert f in flags.split()
    assert "-std=gnu++11" in firmware.CXXFLAGS
    platform = firmware.CORE_ROOT / "platform.txt"
    if platform.exists():  # the version the IDE would pass as -DARDUINO
        m = re.search(r"^version=(\d+)\.(\d+)\.(\d+)", platform.read_text(), re.MULTILINE)
        assert m and firmware.ARDUINO_VERSION == f"{int(m[1])}{int(m[2]):02d}{int(m[3]):02d}"


def test_a_missing_toolchain_is_named_and_the_firmware_skipped(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("PATH", str(tmp_path))  # no avr-gcc, no simavr on it
    monkeypatch.setattr(firmware, "CORE_ROOT", tmp_path / "no-core")
    monkeypatch.setattr(firmware, "SIMAVR_HEADER", tmp_path / "no-simavr" / "sim_avr.h")
    assert firmware.missing_avr()[0] == "gcc-avr" and "arduino-core-avr" in firmware.missing_avr()
    assert firmware.missing_simavr() == ["libsimavr-dev"]
    built = firmware.build()
    out = capsys.readouterr().out
    assert built == {"elf": None, "hex": None, "virtual_uno": None}
    assert "skipped" in out and "gcc-avr" in out and "arduino-core-avr" in out and "libsimavr-dev" in out
    assert "apt-get install gcc-avr avr-libc arduino-core-avr" in out
