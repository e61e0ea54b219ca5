"""Processor-in-the-loop: the control laws as float32 firmware on an STM32F4 (emulated by QEMU
or a real board on a serial port), flown by the master over the serial link (docs/pil.md)."""
