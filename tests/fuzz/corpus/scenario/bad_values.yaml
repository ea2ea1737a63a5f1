dds:
  security: maybe
  vendor: corba
unknown_key: 1
