# pyvisa-sim description of a 6517B (static replies only: syntax smoke test of the driver)
spec: "1.1"
devices:
  k6517b:
    eom:
      GPIB INSTR:
        q: "\n"
        r: "\n"
    error:
      error_queue:
        - q: ':SYST:ERR?'
          default: '0,"No error"'
          command_error: '-222,"Parameter data out of range"'
    dialogues:
      - q: "*IDN?"
        r: "KEITHLEY INSTRUMENTS INC.,MODEL 6517B,4096563,A13/700x"
      - q: ":READ?"
        r: "+8.876000E-10NCOUL,+0000001.250secs,+00007RDNG#"
    properties:
      function:
        default: '"VOLT:DC"'
        getter:
          q: ":SENS:FUNC?"
          r: "{:s}"
        setter:
          q: ":SENS:FUNC {:s}"
        specs:
          type: str
      charge_nplc:
        default: 1.0
        getter:
          q: ":SENS:CHAR:NPLC?"
          r: "{:g}"
        setter:
          q: ":SENS:CHAR:NPLC {:g}"
        specs:
          type: float
          min: 0.01
          max: 10
resources:
  GPIB0::27::INSTR:
    device: k6517b
